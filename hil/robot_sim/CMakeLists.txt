# hil/robot_sim: the simulated IRB120 controller (EGM peer), in-process or over UDP.
add_library(granular_robot_sim STATIC src/simulated_controller.cpp)
add_library(granular::robot_sim ALIAS granular_robot_sim)
target_include_directories(granular_robot_sim PUBLIC include)
target_link_libraries(granular_robot_sim PUBLIC granular::egm granular::motion granular::common PRIVATE fmt::fmt)
granular_warnings(granular_robot_sim)
