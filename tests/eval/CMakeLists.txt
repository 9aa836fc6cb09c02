granular_add_gtest(test_eval_bench
  SOURCES test_seed_streams.cpp test_results_tables.cpp test_suite.cpp test_bench.cpp test_simulated_runner.cpp test_report.cpp test_bench_cli.cpp
    test_transfer_bench.cpp
  LIBS granular::test_cli_runner granular::eval granular::supervisor granular::store nlohmann_json::nlohmann_json fmt::fmt
  LABELS unit)

# The report rendered by headless Chromium (skips when chromium is not installed).
granular_add_gtest(test_eval_report_browser
  SOURCES test_report_browser.cpp
  LIBS granular::eval granular::supervisor granular::store fmt::fmt
  LABELS integration TIMEOUT 120)

# The tables of README.md and docs/results.md against the runs committed in docs/results/.
add_test(NAME results.tables_match_their_runs
  COMMAND granular results --check --root ${PROJECT_SOURCE_DIR})
set_tests_properties(results.tables_match_their_runs PROPERTIES LABELS unit TIMEOUT 60)

# `granular bench` end to end on the simulated cell, a short suite of each kind.
add_test(NAME eval.bench_short_suites
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_short_suites.sh $<TARGET_FILE:granular>)
set_tests_properties(eval.bench_short_suites PROPERTIES LABELS integration TIMEOUT 300)
