#pragma once
// `granular rig up` and `granular rig down`: start and stop the HIL rig (see README, "HIL rig").
namespace CLI {
class App;
}

namespace granular::rig {

/// Adds the `rig` subcommand group to the granular CLI:
///   granular rig up [--dir D] [--cell FILE] [--can udp|udp:H:P|socketcan:IF] [--node-id N]
///                   [--egm-port P] [--seed S] [--material NAME] [--mass-mg M]
///                   [--camera-period-s T] [--detach]
///     starts the rig, writes the cell file, prints where it is; without --detach it serves
///     until Ctrl-C / SIGTERM and then stops the rig; with --detach it returns at once.
///   granular rig down [--dir D]   stops a rig started with --detach from folder D.
/// Bad options throw granular::UsageError; a rig that fails to start, granular::CellFault.
void add_rig_commands(CLI::App& app);

}  // namespace granular::rig
