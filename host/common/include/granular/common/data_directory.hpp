#pragma once
// Where the product's data lives at run time: the motion primitives and their
// demonstrations, the material presets, the example cell files. The layout is the same in
// the build tree and in an installed tree:
//
//   PREFIX/bin/granular            (and the rig's programs)
//   PREFIX/share/granular/motion     primitives.yaml, demos/*.csv
//   PREFIX/share/granular/materials  the material presets (*.yaml)
//   PREFIX/share/granular/cells      example cell files
//   PREFIX/share/granular/controller the robot controller's side: RAPID module, cfg files
//   PREFIX/share/granular/web        the operator page (granular serve)
//
// so the data is found relative to the running executable, never through a path compiled
// in. The build tree's share/granular links to the source folders (CMake sets it up).
#include <filesystem>

namespace granular {

/// The data directory: $GRANULAR_DATA_DIR when set and not empty, else the first
/// `share/granular` found in the running executable's directory or one of its parents (at
/// most six levels up: an installed PREFIX/bin/granular finds PREFIX/share/granular, a test
/// executable deep in the build tree finds the build tree's). Throws granular::UsageError,
/// naming what it looked at, when there is none. Reads /proc/self/exe (Linux).
[[nodiscard]] std::filesystem::path data_directory();

}  // namespace granular
