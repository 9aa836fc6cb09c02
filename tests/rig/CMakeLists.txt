# HIL rig tests (label hil): processes, launcher, the host against the rig across processes.
granular_add_gtest(test_rig_child_process SOURCES test_child_process.cpp
                   LIBS granular::rig_launch LABELS hil TIMEOUT 60)
granular_add_gtest(test_rig_world_link SOURCES test_world_link.cpp
                   LIBS granular::rig_link LABELS hil TIMEOUT 60)
if(TARGET granular-rig-world AND TARGET granular-rig-mcu)
  granular_add_gtest(test_rig_board SOURCES test_rig_board.cpp
                     LIBS granular::rig_launch granular::rig_link granular::can granular::protocol
                          granular::endeffector
                     LABELS hil TIMEOUT 60)
  add_dependencies(test_rig_board granular-rig-world granular-rig-mcu)
endif()
if(TARGET granular-rig-world AND TARGET granular-rig-mcu AND TARGET granular-rig-robot)
  granular_add_gtest(test_rig_full SOURCES test_rig_full.cpp
                     LIBS granular::rig_launch granular::rig_cli granular::can granular::egm
                          granular::perception granular::supervisor
                     LABELS hil TIMEOUT 60)
  add_dependencies(test_rig_full granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera)
endif()
if(TARGET granular-rig-world AND TARGET granular-rig-mcu AND TARGET granular-rig-robot)
  # RUN_SERIAL: its real-time dispense (five processes on their own clocks) gets the
  # machine to itself. Beside another test under ctest -j2 on a 2-core machine (a QEMU boot
  # of the vm tests, the other rig dispense) a motion was starved twice in clean-clone CI
  # runs ("EGM: robot feedback stopped for 1000 ms during a motion") and once in a helper's
  # run ("EGM: refused a reference 10.31 deg from the feedback"). RESOURCE_LOCK is kept for
  # the same reason against RigCanFaults' dispense (tests/reliability).
  add_executable(test_rig_cli test_rig_cli.cpp)
  target_link_libraries(test_rig_cli PRIVATE granular::rig_launch granular::rig_link granular::can
                        nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_rig_cli PRIVATE GRANULAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_compile_options(test_rig_cli PRIVATE -UNDEBUG)
  granular_warnings(test_rig_cli)
  gtest_discover_tests(test_rig_cli PROPERTIES LABELS hil TIMEOUT 420 RESOURCE_LOCK granular_rig_dispense RUN_SERIAL TRUE
                       DISCOVERY_TIMEOUT 60)
  add_dependencies(test_rig_cli granular)
endif()
if(TARGET granular::rig_hardware AND TARGET granular-rig-robot)
  granular_add_gtest(test_rig_hardware_cell SOURCES test_rig_hardware_cell.cpp
                     LIBS granular::rig_hardware granular::rig_cli granular::rig_link granular::can
                     LABELS hil TIMEOUT 120)
  add_dependencies(test_rig_hardware_cell granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera)
endif()
if(TARGET granular::rig_faults)
  granular_add_gtest(test_rig_can_fault_plan SOURCES test_can_fault_plan.cpp
                     LIBS granular::rig_launch granular::rig_faults CLI11::CLI11 LABELS hil unit TIMEOUT 60)
endif()
