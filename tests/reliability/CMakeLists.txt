# The reliability suite (CTest label `reliability`): faults on the links and the process,
# bad input everywhere. Each test runs well under a minute, but the rig dispense under CAN
# faults (label slow).
granular_add_gtest(test_reliability_can
  SOURCES test_can_faults.cpp
  LIBS granular::endeffector granular::can granular::firmware_sim granular::rig_faults
  LABELS reliability TIMEOUT 120)

granular_add_gtest(test_reliability_egm
  SOURCES test_egm_faults.cpp
  LIBS granular::egm granular::robot_sim granular::motion
  LABELS reliability TIMEOUT 120)

granular_add_gtest(test_reliability_bad_input
  SOURCES test_bad_input.cpp
  LIBS granular::endeffector granular::can granular::firmware_sim fmt::fmt
  LABELS reliability TIMEOUT 120)
add_dependencies(test_reliability_bad_input granular)

# kill -9 of the `granular` binary mid-dispense, then recovery on the in-process cell.
granular_add_gtest(test_reliability_crash
  SOURCES test_crash_recovery.cpp
  LIBS granular::cell granular::supervisor granular::store fmt::fmt
  LABELS reliability TIMEOUT 120)
add_dependencies(test_reliability_crash granular)

# The EGM session on the HIL rig across processes: the keepalive between motions, and a
# host that truly stops (SIGSTOP) losing its session to the controller's 1 s comm timeout.
add_executable(reliability_egm_hold_host egm_hold_host.cpp)
target_link_libraries(reliability_egm_hold_host PRIVATE granular::egm granular::motion)
granular_warnings(reliability_egm_hold_host)
granular_add_gtest(test_reliability_rig_egm
  SOURCES test_rig_egm.cpp
  LIBS granular::rig_launch granular::rig_link
  LABELS reliability hil TIMEOUT 120)
target_compile_definitions(test_reliability_rig_egm PRIVATE
  HOLD_HOST_PROGRAM="$<TARGET_FILE:reliability_egm_hold_host>")
add_dependencies(test_reliability_rig_egm reliability_egm_hold_host granular-rig-world granular-rig-mcu
                 granular-rig-robot)

# Faults on the host's links during whole gpr dispenses on the in-process cell. The models
# come from one trained store (fixture `reliability_models`: DispenseFaultsSetup trains it,
# about a minute), shared read-only by the dispense tests (each well under a minute).
add_executable(test_reliability_dispense_faults test_dispense_faults.cpp)
target_link_libraries(test_reliability_dispense_faults PRIVATE granular::cell granular::adapters granular::supervisor
                      granular::store granular::can granular::egm granular::rig_faults
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(test_reliability_dispense_faults PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(test_reliability_dispense_faults PRIVATE -UNDEBUG)
granular_warnings(test_reliability_dispense_faults)
add_test(NAME reliability_models COMMAND test_reliability_dispense_faults
         --gtest_filter=DispenseFaultsSetup.TrainTheModels)
# RUN_SERIAL: a minute of full CPU must not starve the real-time rig tests running beside it.
set_tests_properties(reliability_models PROPERTIES LABELS reliability TIMEOUT 600 RUN_SERIAL TRUE
                     FIXTURES_SETUP reliability_models)
gtest_discover_tests(test_reliability_dispense_faults TEST_FILTER "DispenseFaults.*"
                     PROPERTIES LABELS reliability TIMEOUT 120 FIXTURES_REQUIRED reliability_models
                     DISCOVERY_TIMEOUT 60)

# CAN faults on the HIL rig across processes: the MCU process damages the frames on its end
# of the bus during a real `granular dispense` (with one 1 s bus-off), and a host SIGKILLed
# while the motor runs. The dispense uses the rig tests' trained store (fixture `rig_models`,
# tests/rig) and runs in real time (label realtime, as the rig's dispenses in tests/rig).
add_executable(reliability_can_vibrate_host can_vibrate_host.cpp)
target_link_libraries(reliability_can_vibrate_host PRIVATE granular::endeffector granular::can)
granular_warnings(reliability_can_vibrate_host)
add_executable(test_reliability_rig_can test_rig_can_faults.cpp)
target_link_libraries(test_reliability_rig_can PRIVATE granular::rig_launch granular::rig_link granular::rig_cli granular::can
                      granular::store nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_options(test_reliability_rig_can PRIVATE -UNDEBUG)
target_include_directories(test_reliability_rig_can PRIVATE ${PROJECT_SOURCE_DIR}/tests)
granular_warnings(test_reliability_rig_can)
# Registered with add_test, not gtest_discover_tests: the latter flattens a list-valued
# property (LABELS "reliability;hil") into the property/value pairs, which silently lost
# FIXTURES_REQUIRED and RESOURCE_LOCK (the dispense then ran before its fixture in CI).
set(rig_dispense RigCanFaults.ADispenseAcrossProcessesUnderCanFaultsAndABusOffSucceedsOrFailsSafely)
set(rig_killed RigCanFaults.AHostKilledWhileTheMotorRunsTheFirmwareFailsafeStopsIt)
add_test(NAME ${rig_dispense} COMMAND test_reliability_rig_can --gtest_filter=${rig_dispense})
set_tests_properties(${rig_dispense} PROPERTIES LABELS "reliability;hil;slow;realtime" TIMEOUT 450
                     FIXTURES_REQUIRED rig_models ${GRANULAR_RIG_LANE_B}
                     ENVIRONMENT "GRANULAR_STATE_DIR=${PROJECT_BINARY_DIR}/test-state/rig_can_dispense")
add_test(NAME ${rig_killed} COMMAND test_reliability_rig_can --gtest_filter=${rig_killed})
set_tests_properties(${rig_killed} PROPERTIES LABELS "reliability;hil" TIMEOUT 120)
target_compile_definitions(test_reliability_rig_can PRIVATE GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}"
  VIBRATE_HOST_PROGRAM="$<TARGET_FILE:reliability_can_vibrate_host>")
add_dependencies(test_reliability_rig_can reliability_can_vibrate_host granular granular-rig-world
                 granular-rig-mcu granular-rig-robot granular-rig-camera)
