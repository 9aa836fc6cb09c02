# hil/: the hardware-in-the-loop rig: the world model, the simulated robot controller, the
# simulated camera, the simulated MCU and the rig launcher. May depend on shared/, the
# firmware application with the simulated board, and the host libraries it needs.
set(GRANULAR_HIL_COMPONENTS world robot_sim camera_sim cell rig vm)
foreach(component IN LISTS GRANULAR_HIL_COMPONENTS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
