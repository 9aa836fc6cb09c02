#pragma once
// Runs one command line through CLI11 commands as one process of `granular` would: a fresh
// CLI::App with the commands `add` registers, stdout captured and returned. Whatever the
// command throws (CLI::ParseError, granular::UsageError, ...) reaches the caller; stdout is
// released first.
#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace granular::testing {

inline std::string run_cli(const std::function<void(CLI::App&)>& add,
                           const std::vector<std::string>& args) {
  std::vector<const char*> argv{"granular"};
  for (const auto& a : args) argv.push_back(a.c_str());
  CLI::App app{"granular"};
  add(app);
  ::testing::internal::CaptureStdout();
  try {
    app.parse(static_cast<int>(argv.size()), const_cast<char**>(argv.data()));
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
  return ::testing::internal::GetCapturedStdout();
}

}  // namespace granular::testing
