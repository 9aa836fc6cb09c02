granular_add_benchmark(bench_firmware SOURCES bench_firmware.cpp LIBS granular::firmware_sim)
