granular_add_benchmark(bench_perception SOURCES bench_perception.cpp
  LIBS granular::perception granular::opencv_imgcodecs)
target_include_directories(bench_perception PRIVATE ${PROJECT_SOURCE_DIR}/tests/perception)
