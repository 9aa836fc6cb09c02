# HIL rig tests (label hil): processes, launcher, the host against the rig across processes.
set(GRANULAR_RIG_PROGRAMS granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera)

granular_add_gtest(test_rig_child_process SOURCES test_child_process.cpp
                   LIBS granular::rig_launch LABELS hil TIMEOUT 60)
granular_add_gtest(test_rig_world_link SOURCES test_world_link.cpp
                   LIBS granular::rig_link LABELS hil TIMEOUT 60)
granular_add_gtest(test_rig_can_fault_plan SOURCES test_can_fault_plan.cpp
                   LIBS granular::rig_launch granular::rig_faults CLI11::CLI11 LABELS unit)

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

# RUN_SERIAL: its real-time dispense (five processes on their own clocks) gets the machine
# to itself. Beside another test under ctest -j2 on a 2-core machine (a QEMU boot of the vm
# tests, the other rig dispense) a motion was starved in clean-clone CI runs ("EGM: robot
# feedback stopped for 1000 ms during a motion"). RESOURCE_LOCK keeps it apart from
# RigCanFaults' dispense (tests/reliability) for the same reason.
granular_add_gtest(test_rig_cli SOURCES test_rig_cli.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can nlohmann_json::nlohmann_json
                   LABELS hil slow TIMEOUT 1800
                   PROPERTIES RESOURCE_LOCK granular_rig_dispense RUN_SERIAL TRUE)
add_dependencies(test_rig_cli granular)

# Ctrl-C during a real rig dispense, then the next dispense (some 3-5 min of real time): runs
# alone, as RigCli's dispense.
granular_add_gtest(test_rig_safe_stop SOURCES test_rig_safe_stop.cpp
                   LIBS granular::rig_launch granular::rig_link granular::rig_cli granular::can
                        granular::store
                   LABELS hil slow TIMEOUT 600
                   PROPERTIES RESOURCE_LOCK granular_rig_dispense RUN_SERIAL TRUE)
add_dependencies(test_rig_safe_stop granular ${GRANULAR_RIG_PROGRAMS})

# The rig with its MT-SICS balance (`--scale mt-sics`): a whole dispense weighed by the
# balance. Serial like RigCli's dispense, for the same reason.
granular_add_gtest(test_rig_balance SOURCES test_rig_balance.cpp
                   LIBS granular::rig_launch granular::rig_link granular::supervisor granular::can
                        granular::protocol nlohmann_json::nlohmann_json
                   LABELS hil slow TIMEOUT 420
                   PROPERTIES RESOURCE_LOCK granular_rig_dispense RUN_SERIAL TRUE)
add_dependencies(test_rig_balance granular ${GRANULAR_RIG_PROGRAMS} granular-rig-balance)
granular_add_gtest(test_rig_calibration SOURCES test_rig_calibration.cpp
                   LIBS granular::rig_launch granular::rig_link granular::can granular::protocol
                        nlohmann_json::nlohmann_json
                   LABELS hil slow TIMEOUT 480
                   PROPERTIES RESOURCE_LOCK granular_rig_dispense RUN_SERIAL TRUE)
add_dependencies(test_rig_calibration granular ${GRANULAR_RIG_PROGRAMS})
