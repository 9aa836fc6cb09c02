# hil/rig: the HIL rig across processes: the rig process (granular-rig) hosting the world and
# serving the simulated board on a CAN bus, the simulated controller over EGM/UDP and the
# camera as an image folder; the launcher (`granular rig up|down`) and process control.
add_library(granular_rig_launch
  src/can_fault_plan.cpp
  src/child_process.cpp
  src/endpoints.cpp
  src/launcher.cpp)
add_library(granular::rig_launch ALIAS granular_rig_launch)
target_include_directories(granular_rig_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_rig_launch PUBLIC granular::common PRIVATE yaml-cpp CLI11::CLI11)
granular_warnings(granular_rig_launch)

# The CAN fault model (FaultyCanBus): the MCU process's --can-* faults and the reliability
# tests' in-process faults.
add_library(granular_rig_faults src/faulty_can_bus.cpp)
add_library(granular::rig_faults ALIAS granular_rig_faults)
target_include_directories(granular_rig_faults PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_rig_faults PUBLIC granular::can granular::common)
granular_warnings(granular_rig_faults)

# The physics link between the rig's processes (shared memory; see world_link.hpp).
add_library(granular_rig_link src/world_link.cpp)
add_library(granular::rig_link ALIAS granular_rig_link)
target_include_directories(granular_rig_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_rig_link PUBLIC granular::common)
granular_warnings(granular_rig_link)

# The camera's frame folder (PNG via imgcodecs; kept out of the launcher so that programs for
# the VM need no imgcodecs and its 180 MB of shared libraries).
add_library(granular_rig_camera src/camera_folder.cpp)
add_library(granular::rig_camera ALIAS granular_rig_camera)
target_include_directories(granular_rig_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_rig_camera PUBLIC granular::opencv_core
                      PRIVATE granular::opencv_imgcodecs fmt::fmt)
granular_warnings(granular_rig_camera)

# `granular rig up|down` for host/cli.
add_library(granular_rig_cli src/commands.cpp src/cell_file.cpp)
add_library(granular::rig_cli ALIAS granular_rig_cli)
target_link_libraries(granular_rig_cli PUBLIC granular::rig_launch granular::rig_link granular::supervisor CLI11::CLI11
                      PRIVATE fmt::fmt)
granular_warnings(granular_rig_cli)

# The rig's processes, one executable each, next to `granular` (the launcher finds them
# there).
function(granular_rig_program role)
  add_executable(granular-rig-${role} src/${role}_main.cpp)
  target_link_libraries(granular-rig-${role} PRIVATE granular::rig_launch granular::rig_link
                        CLI11::CLI11 fmt::fmt ${ARGN})
  set_target_properties(granular-rig-${role} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  granular_warnings(granular-rig-${role})
endfunction()

granular_rig_program(world granular::world)
granular_rig_program(mcu granular::firmware_sim granular::can granular::rig_faults)
granular_rig_program(robot granular::robot_sim)
granular_rig_program(camera granular::rig_camera granular::opencv_core)
granular_rig_program(balance granular::balance_sim)

# `granular rig up` starts these programs: build them with granular.
foreach(role world mcu robot camera balance)
  add_dependencies(granular granular-rig-${role})
endforeach()
