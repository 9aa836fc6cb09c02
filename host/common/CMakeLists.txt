# host/common: the clock interface (real and virtual time), the error types, the data
# directory and small shared utilities.
add_library(granular_common STATIC src/clock.cpp src/data_directory.cpp src/stop.cpp)
add_library(granular::common ALIAS granular_common)
target_include_directories(granular_common PUBLIC include)
target_compile_features(granular_common PUBLIC cxx_std_20)
granular_warnings(granular_common)
