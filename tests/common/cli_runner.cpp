#include "common/cli_runner.hpp"

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

namespace granular::testing {

std::string run_cli(const std::function<void(CLI::App&)>& add,
                    const std::vector<std::string>& args) {
  std::vector<const char*> argv{"granular"};
  for (const auto& a : args) argv.push_back(a.c_str());
  CLI::App app{"granular"};
  add(app);
  ::testing::internal::CaptureStdout();
  try {
    app.parse(static_cast<int>(argv.size()), const_cast<char**>(argv.data()));
  } catch (const CLI::ParseError& e) {
    ::testing::internal::GetCapturedStdout();
    throw CliParseError(e.what(), e.get_name(), e.get_exit_code());
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
  return ::testing::internal::GetCapturedStdout();
}

}  // namespace granular::testing
