#pragma once
// The supervisor's CLI commands:
//   granular dispense --target MG [--cell FILE] [--strategy NAME]
//                     [--container MG] [--material NAME|FILE] [--seed N] [--store FILE] [--json]
//   granular status [--cell FILE]
//   granular train --trials N [--cell FILE] [--material NAME|FILE] [--seed N] [--store FILE]
//   granular store export --csv [--table trials|dispenses] [--store FILE] [--out FILE]
// Bad input throws granular::UsageError (exit 2); a cell fault granular::CellFault (exit 1).

#include "granular/supervisor/session.hpp"

#include "granular/common/cli_fwd.hpp"

namespace granular::cli {

/// Registers the commands on `app`. `backends` supplies the cells and the models.
void add_supervisor_commands(CLI::App& app, supervisor::CellBackends backends);

}  // namespace granular::cli
