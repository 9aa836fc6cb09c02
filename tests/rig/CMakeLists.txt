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
  granular_add_gtest(test_rig_cli SOURCES test_rig_cli.cpp
                     LIBS granular::rig_launch granular::rig_link granular::can nlohmann_json::nlohmann_json
                     LABELS hil TIMEOUT 300)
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
