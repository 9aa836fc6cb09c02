# The board application: freestanding C++ (no heap, no exceptions, no RTTI), -Werror.
add_library(granular_firmware_app STATIC
  src/application.cpp
  src/calibration.cpp
  src/calibration_store.cpp
  src/can_node.cpp
  src/crc32.cpp
  src/low_pass_filter.cpp
  src/pulse_engine.cpp
  src/scale_pipeline.cpp
  src/settled_estimator.cpp
  src/spike_filter.cpp
  src/stability_detector.cpp)
add_library(granular::firmware_app ALIAS granular_firmware_app)
target_include_directories(granular_firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_firmware_app PUBLIC granular::protocol)
target_compile_features(granular_firmware_app PUBLIC cxx_std_20)
target_compile_options(granular_firmware_app PRIVATE -fno-exceptions -fno-rtti -fno-math-errno)
granular_werror(granular_firmware_app)
