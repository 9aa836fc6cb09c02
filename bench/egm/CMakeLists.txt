granular_add_benchmark(bench_egm SOURCES bench_egm.cpp LIBS granular::egm Threads::Threads)
