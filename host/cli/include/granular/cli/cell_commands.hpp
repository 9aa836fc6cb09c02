#pragma once
// `granular cell check` (plans every primitive at a cell file's containers, offline) and
// `granular teach` (writes the arm's present position into a cell file).

#include "granular/common/cli_fwd.hpp"

namespace granular::cli {

void add_cell_commands(CLI::App& app);

}  // namespace granular::cli
