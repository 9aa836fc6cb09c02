# hil/world: the simulated physical world of the cell (material height field, the tool
# against the material, scoop contents, the scale pan, the camera). Depends only on
# host/common (the clock's time type), Eigen, OpenCV core/imgproc and yaml-cpp: never on
# planner code (the honesty rule, see README.md).
add_library(granular_world STATIC
  src/material.cpp
  src/height_field.cpp
  src/initial_state.cpp
  src/scoop_contents.cpp
  src/scale_model.cpp
  src/camera.cpp
  src/world.cpp
  src/scripted_tool.cpp
  src/calibrate.cpp
  src/mismatch.cpp)
add_library(granular::world ALIAS granular_world)
target_include_directories(granular_world PUBLIC include)
target_link_libraries(granular_world
  PUBLIC granular::common Eigen3::Eigen granular::opencv_core
  PRIVATE granular::opencv_imgproc yaml-cpp fmt::fmt)
target_compile_features(granular_world PUBLIC cxx_std_20)
granular_warnings(granular_world)
