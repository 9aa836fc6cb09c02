#pragma once
// `granular perceive`: analyse one image of the source container.

#include "granular/common/cli_fwd.hpp"

namespace granular::perception {

/// Adds `perceive --image FILE --mass MG [--density MG_PER_MM3] [--cell FILE] [--json]
/// [--overlay OUT.png]` to the app. Without a camera section in the cell file the container
/// is found automatically. Bad arguments or files throw granular::UsageError; an image the
/// pipeline cannot analyse throws PerceptionError (a CellFault).
void add_perception_commands(CLI::App& app);

}  // namespace granular::perception
