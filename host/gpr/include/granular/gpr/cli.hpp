#pragma once
// `granular model fit|predict|invert|check` (see README.md for the full usage).
// Bad input throws granular::UsageError (the program exits 2).
#include <map>
#include <string>
#include <string_view>

namespace CLI {
class App;
}

namespace granular::gpr {

/// Adds the `model` command and its subcommands to the program.
void add_gpr_commands(CLI::App& app);

/// Parses "a=1.5,b=2" into a map. Throws granular::UsageError naming the bad item.
std::map<std::string, double> parse_assignments(std::string_view text, std::string_view option);

}  // namespace granular::gpr
