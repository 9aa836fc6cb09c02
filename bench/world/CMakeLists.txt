# The world's step rate (simulated seconds per wall second) and the calibration table.
granular_add_benchmark(bench_world SOURCES bench_world.cpp LIBS granular::world)
add_executable(world_calibrate world_calibrate.cpp)
target_link_libraries(world_calibrate PRIVATE granular::world)
set_target_properties(world_calibrate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
granular_warnings(world_calibrate)
