granular_add_gtest(test_common_clock SOURCES test_clock.cpp LIBS granular::common LABELS unit)
granular_add_gtest(test_common_stop SOURCES test_stop.cpp LIBS granular::common LABELS unit)

# run_cli (cli_runner.hpp): the one test source that includes CLI11.
add_library(granular_test_cli_runner STATIC cli_runner.cpp)
target_include_directories(granular_test_cli_runner PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(granular_test_cli_runner PUBLIC granular::common PRIVATE CLI11::CLI11 GTest::gtest)
granular_warnings(granular_test_cli_runner)
add_library(granular::test_cli_runner ALIAS granular_test_cli_runner)
