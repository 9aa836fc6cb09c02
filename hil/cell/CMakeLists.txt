# hil/cell: the in-process simulated cell (world + simulated board + simulated robot
# controller + camera on one VirtualClock, wired to the host side's real code through
# in-memory transports) and the `granular` CLI backends.
add_library(granular_cell STATIC src/simulated_cell.cpp)
add_library(granular::cell ALIAS granular_cell)
target_include_directories(granular_cell PUBLIC include)
target_compile_features(granular_cell PUBLIC cxx_std_20)
target_link_libraries(granular_cell
  PUBLIC granular::supervisor granular::adapters granular::world granular::can granular::egm
         granular::robot_sim
  PRIVATE granular::firmware_sim granular::endeffector granular::motion granular::perception fmt::fmt)
granular_warnings(granular_cell)
