# The world's step rate (simulated seconds per wall second) and the calibration table.
granular_add_benchmark(bench_world SOURCES bench_world.cpp LIBS granular::world)
add_executable(world_calibrate world_calibrate.cpp)
target_link_libraries(world_calibrate PRIVATE granular::world)
set_target_properties(world_calibrate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
granular_warnings(world_calibrate)
# The same figures through host/motion's real primitives (joint trajectories + FK).
add_executable(world_calibrate_primitives world_calibrate_primitives.cpp)
target_link_libraries(world_calibrate_primitives PRIVATE granular::world granular::motion)
set_target_properties(world_calibrate_primitives PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
granular_warnings(world_calibrate_primitives)
