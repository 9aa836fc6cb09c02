# hil/rig: the HIL rig across processes: the rig process (granular-rig) hosting the world and
# serving the simulated board on a CAN bus, the simulated controller over EGM/UDP and the
# camera as an image folder; the launcher (`granular rig up|down`) and process control.
add_library(granular_rig_launch
  src/child_process.cpp
  src/endpoints.cpp
  src/launcher.cpp
  src/camera_folder.cpp)
add_library(granular::rig_launch ALIAS granular_rig_launch)
target_include_directories(granular_rig_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_rig_launch PUBLIC granular::common granular::opencv_core
                      PRIVATE granular::opencv_imgcodecs yaml-cpp fmt::fmt)
granular_warnings(granular_rig_launch)
