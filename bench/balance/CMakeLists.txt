# The balance's settled value: the host's estimate on the SIR stream against the stable flag
# (a bench command with its own main; real time).
granular_add_benchmark(bench_balance_settling SOURCES bench_balance_settling.cpp
                       LIBS granular::balance granular::balance_sim granular::world CLI11::CLI11
                            nlohmann_json::nlohmann_json fmt::fmt)
