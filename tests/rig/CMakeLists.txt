# HIL rig tests (label hil): processes, launcher, the host against the rig across processes.
set(GRANULAR_RIG_PROGRAMS granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera)

granular_add_gtest(test_rig_child_process SOURCES test_child_process.cpp
                   LIBS granular::rig_launch LABELS hil TIMEOUT 60)
granular_add_gtest(test_rig_world_link SOURCES test_world_link.cpp
                   LIBS granular::rig_link LABELS hil TIMEOUT 60)
granular_add_gtest(test_rig_can_fault_plan SOURCES test_can_fault_plan.cpp
                   LIBS granular::test_cli_runner granular::rig_launch granular::rig_faults LABELS unit)

granular_add_gtest(test_rig_board SOURCES test_rig_board.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can granular::protocol
                        granular::endeffector
                   LABELS hil TIMEOUT 60)
add_dependencies(test_rig_board granular-rig-world granular-rig-mcu)

granular_add_gtest(test_rig_full SOURCES test_rig_full.cpp
                   LIBS granular::rig_launch granular::rig_cli granular::can granular::egm
                        granular::perception granular::supervisor
                   LABELS hil TIMEOUT 60)
add_dependencies(test_rig_full ${GRANULAR_RIG_PROGRAMS})

# The rig's whole dispenses run in real time (label `realtime`), each alone or in one of two
# lanes (GRANULAR_RIG_LANE_A, _B: see tests/CMakeLists.txt). Most of them
# dispense with gpr on the fixture `rig_models`'s trained store (test_rig_models.cpp: the rig
# cell's simulated twin, trained in virtual time once per build tree), which takes a minute
# where the untrained baseline takes two or three.
add_executable(test_rig_models test_rig_models.cpp)
target_link_libraries(test_rig_models PRIVATE granular::rig_launch granular::rig_cli
                      granular::adapters granular::store granular::supervisor GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(test_rig_models PRIVATE GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_include_directories(test_rig_models PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(test_rig_models PRIVATE -UNDEBUG)
granular_warnings(test_rig_models)
add_dependencies(test_rig_models granular)
add_test(NAME RigModels.TrainedOnTheRigCellsSimulatedTwin COMMAND test_rig_models)
set_tests_properties(RigModels.TrainedOnTheRigCellsSimulatedTwin PROPERTIES
                     LABELS "hil;realtime" TIMEOUT 600 FIXTURES_SETUP rig_models RUN_SERIAL TRUE
                     ENVIRONMENT "GRANULAR_STATE_DIR=${PROJECT_BINARY_DIR}/test-state/test_rig_models")

granular_add_gtest(test_rig_cli SOURCES test_rig_cli.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can nlohmann_json::nlohmann_json
                   LABELS hil slow realtime TIMEOUT 900
                   PROPERTIES FIXTURES_REQUIRED rig_models ${GRANULAR_RIG_LANE_B})
add_dependencies(test_rig_cli granular)

# The fresh install: it trains on the rig's arm (8-16 cycles, five to eight minutes of real
# time), so it needs no fixture.
granular_add_gtest(test_rig_first_use SOURCES test_rig_first_use.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can
                   LABELS hil slow realtime TIMEOUT 1800
                   PROPERTIES ${GRANULAR_RIG_LANE_A})
add_dependencies(test_rig_first_use granular ${GRANULAR_RIG_PROGRAMS})

# Ctrl-C during a real rig dispense (baseline, sure to run the motor), then the next
# dispense (gpr on the trained store).
granular_add_gtest(test_rig_safe_stop SOURCES test_rig_safe_stop.cpp
                   LIBS granular::rig_launch granular::rig_link granular::rig_cli granular::can
                        granular::store
                   LABELS hil slow realtime TIMEOUT 600
                   PROPERTIES FIXTURES_REQUIRED rig_models ${GRANULAR_RIG_LANE_B})
add_dependencies(test_rig_safe_stop granular ${GRANULAR_RIG_PROGRAMS})

# The rig with its MT-SICS balance (`--scale mt-sics`): a whole baseline dispense weighed by
# the balance while the board runs the motor.
granular_add_gtest(test_rig_balance SOURCES test_rig_balance.cpp
                   LIBS granular::rig_launch granular::rig_link granular::supervisor granular::can
                        granular::protocol nlohmann_json::nlohmann_json
                   LABELS hil slow realtime TIMEOUT 420
                   PROPERTIES ${GRANULAR_RIG_LANE_A})
add_dependencies(test_rig_balance granular ${GRANULAR_RIG_PROGRAMS} granular-rig-balance)

# Commissioning the board on the rig: refused uncalibrated, `scale calibrate` and `scale
# identify` answered on stdin, then a gpr dispense on the trained store.
granular_add_gtest(test_rig_calibration SOURCES test_rig_calibration.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can granular::protocol
                        nlohmann_json::nlohmann_json
                   LABELS hil slow realtime TIMEOUT 480
                   PROPERTIES FIXTURES_REQUIRED rig_models ${GRANULAR_RIG_LANE_B})
add_dependencies(test_rig_calibration granular ${GRANULAR_RIG_PROGRAMS})
