granular_add_benchmark(bench_strategies SOURCES bench_strategies.cpp
  LIBS granular::cell granular::adapters granular::supervisor granular::store fmt::fmt)
granular_add_benchmark(bench_cell SOURCES bench_cell.cpp
  LIBS granular::cell granular::adapters granular::supervisor granular::store fmt::fmt)
