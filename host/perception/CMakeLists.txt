# host/perception: segmentation, mass map, distribution score, k-means, paths; cameras;
# `granular perceive`. Depends on host/common and Debian OpenCV, yaml-cpp, CLI11, fmt, json.
add_library(granular_perception STATIC
  src/calibration.cpp
  src/camera_calibration.cpp
  src/lens.cpp
  src/camera.cpp
  src/segmentation.cpp
  src/mass_map.cpp
  src/score.cpp
  src/clustering.cpp
  src/paths.cpp
  src/scoop_inputs.cpp
  src/analysis.cpp
  src/overlay.cpp
  src/cell_config.cpp
  src/camera_commands.cpp
  src/commands.cpp)
add_library(granular::perception ALIAS granular_perception)
target_include_directories(granular_perception PUBLIC include)
target_link_libraries(granular_perception
  PUBLIC granular::common granular::opencv_core granular::opencv_imgproc CLI11::CLI11
         granular::opencv_calib3d
  PRIVATE granular::opencv_imgcodecs granular::opencv_videoio yaml-cpp fmt::fmt nlohmann_json::nlohmann_json)
granular_warnings(granular_perception)
