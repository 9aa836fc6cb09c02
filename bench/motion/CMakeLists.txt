granular_add_benchmark(bench_motion SOURCES bench_motion.cpp LIBS granular::motion)
