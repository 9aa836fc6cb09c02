#pragma once
// The commands of a laboratory balance that speaks MT-SICS (host/balance):
//   granular scale read (--cell FILE | --device PATH [--baud N] | --tcp HOST:PORT)
//                       [--samples N] [--timeout-ms N] [--json]
//   granular scale info (--cell FILE | --device PATH [--baud N] | --tcp HOST:PORT)
//                       [--timeout-ms N]
// `read` prints one reading per line (with --json: {"t_s":..., "mass_mg":..., "stable":...});
// `info` prints the balance's identification as one JSON object {"kind", "serial", "model",
// "capacity_g"}. --cell takes the balance from the cell file's `scale` section (kind
// mt-sics). Bad options throw granular::UsageError (exit 2); a balance that does not answer
// is a granular::CellFault (exit 1).

#include "granular/common/cli_fwd.hpp"

namespace granular::cli {

/// Registers `granular scale` on `app`.
void add_scale_commands(CLI::App& app);

}  // namespace granular::cli
