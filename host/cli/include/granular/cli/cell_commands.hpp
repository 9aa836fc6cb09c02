#pragma once
// `granular cell check` (plans every primitive at a cell file's containers, offline) and
// `granular teach` (writes the arm's present position into a cell file).

namespace CLI {
class App;  // CLI11's; only its .cpp needs the whole (heavy) header
}  // namespace CLI

namespace granular::cli {

void add_cell_commands(CLI::App& app);

}  // namespace granular::cli
