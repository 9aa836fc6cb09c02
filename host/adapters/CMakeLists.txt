# host/adapters: the supervisor's ports over the real host code: the scale and motor over the
# end-effector board's client (BoardScale) or over an MT-SICS balance with the board's motor
# (BalanceScale), the robot over EGM and motion primitives
# (EgmRobot), perception over a camera (CameraPerception), and the scoop and pour models over
# host/gpr (GprModelSet). The in-process simulated cell, the HIL rig and a real cell all use
# these same adapters.
add_library(granular_adapters STATIC
  src/balance_scale.cpp
  src/board_scale.cpp
  src/camera_perception.cpp
  src/cell_check.cpp
  src/egm_robot.cpp
  src/motion_safety.cpp
  src/teach.cpp
  src/gpr_models.cpp
  src/seen_scoop_model.cpp)
add_library(granular::adapters ALIAS granular_adapters)
target_include_directories(granular_adapters PUBLIC include)
target_compile_features(granular_adapters PUBLIC cxx_std_20)
target_link_libraries(granular_adapters
  PUBLIC granular::supervisor granular::endeffector granular::egm granular::motion granular::perception
         granular::gpr granular::balance
  PRIVATE fmt::fmt yaml-cpp granular::opencv_imgcodecs)
granular_warnings(granular_adapters)
