# host/hardware: the hardware cell: a CellSession that reaches a cell only over its cell
# file's transports (the board on a CAN bus, the robot over EGM/UDP, the camera from a folder
# or a V4L2 device; an MT-SICS balance when the file's scale says so), in real time. A real cell's file and the HIL rig's are opened alike.
add_library(granular_hardware STATIC src/hardware_cell.cpp)
add_library(granular::hardware ALIAS granular_hardware)
target_include_directories(granular_hardware PUBLIC include)
target_compile_features(granular_hardware PUBLIC cxx_std_20)
target_link_libraries(granular_hardware PUBLIC granular::supervisor granular::egm
  PRIVATE granular::adapters granular::balance granular::can granular::endeffector granular::egm granular::motion
          granular::perception fmt::fmt)
granular_warnings(granular_hardware)
