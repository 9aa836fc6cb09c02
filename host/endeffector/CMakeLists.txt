# host/endeffector: the host's client of the end-effector board (scale, vibration, heartbeat,
# faults) over a CanBus. Depends on shared/, host/common, host/can.
add_library(granular_endeffector STATIC src/end_effector_client.cpp src/board_calibration.cpp)
add_library(granular::endeffector ALIAS granular_endeffector)
target_include_directories(granular_endeffector PUBLIC include)
target_link_libraries(granular_endeffector PUBLIC granular::can granular::protocol granular::common
                      PRIVATE fmt::fmt Eigen3::Eigen)
granular_warnings(granular_endeffector)
