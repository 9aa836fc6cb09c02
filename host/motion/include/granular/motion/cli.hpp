#pragma once
// `granular robot ...`: inspect the IRB120 model and the motion primitives.
//   granular robot fk J1 J2 J3 J4 J5 J6          tool0 and scoop poses (JSON)
//   granular robot ik X Y Z [--quat W X Y Z | --zyx-deg RZ RY RX] [--scoop] [--near J1..J6]
//                                                 nearest in-limit solution + all 8 (JSON)
//   granular robot primitive plan NAME [options]  sampled trajectory as CSV (t_s,j1..j6),
//                                                 with the planned duration in a comment
// NAME: home, approach, scrape, scoop, level, pour, shake, transfer.
// Bad arguments throw granular::UsageError (exit 2); unplannable motions PlanningError.

#include "granular/common/cli_fwd.hpp"

namespace granular::motion {
/// Registers the `robot` subcommand on `app`.
void add_motion_commands(CLI::App& app);
}  // namespace granular::motion
