granular_add_benchmark(bench_gpr SOURCES bench_gpr.cpp LIBS granular::gpr)
