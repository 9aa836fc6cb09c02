# hil/: the hardware-in-the-loop rig: the world model, the simulated robot controller, the
# simulated camera, the simulated MCU and the rig launcher. May depend on shared/, the
# firmware application with the simulated board, and the host libraries it needs.
foreach(component world robot_sim balance_sim cell rig vm)
  add_subdirectory(${component})
endforeach()
