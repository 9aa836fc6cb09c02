# host/eval: the bench (suites, runner seam, summaries, JSON), the model evaluation and the
# HTML report, and the `granular bench` command (its queue suite through host/server's dosing
# server). Depends on host/supervisor's public API.
add_library(granular_eval STATIC
  src/seed_streams.cpp src/suite.cpp src/bench.cpp src/simulated_runner.cpp src/progress_bar.cpp src/svg.cpp
  src/model_evaluation.cpp src/report_html.cpp src/results_tables.cpp src/commands.cpp src/queue_bench.cpp
  src/transfer_bench.cpp)
add_library(granular::eval ALIAS granular_eval)
target_include_directories(granular_eval PUBLIC include)
target_compile_features(granular_eval PUBLIC cxx_std_20)
target_link_libraries(granular_eval PUBLIC granular::common granular::store granular::supervisor CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE granular::server PkgConfig::CPP_HTTPLIB fmt::fmt)
granular_warnings(granular_eval)
