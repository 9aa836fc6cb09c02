#pragma once
// Runs one command line through CLI11 commands as one process of `granular` would: a fresh
// CLI::App with the commands `add` registers, stdout captured and returned. What the command
// throws (granular::UsageError, CellFault, ...) reaches the caller, stdout released first; a
// CLI11 parse error (an unknown, malformed or missing option) arrives as CliParseError, so a
// test needs no CLI11 header, the heaviest in the build (cli_runner.cpp includes it, once).
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "granular/common/cli_fwd.hpp"

namespace granular::testing {

/// CLI11's ParseError as the runner rethrows it.
struct CliParseError : std::runtime_error {
  CliParseError(const std::string& what, std::string kind_name, int exit_code_value)
      : std::runtime_error(what), kind(std::move(kind_name)), exit_code(exit_code_value) {}
  std::string kind;  ///< CLI11's name for it: "RequiredError", "ConversionError", ...
  int exit_code;     ///< the exit status CLI11 gives it
};

std::string run_cli(const std::function<void(CLI::App&)>& add,
                    const std::vector<std::string>& args);

/// The kind of the CliParseError `f` throws ("RequiredError", ...); "" when it throws none.
inline std::string parse_error_kind(const std::function<void()>& f) {
  try {
    f();
  } catch (const CliParseError& e) {
    return e.kind;
  }
  return "";
}

}  // namespace granular::testing
