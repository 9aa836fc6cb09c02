#pragma once
// World mismatches: named, documented ways in which the simulated world departs from what
// the host side assumes about it (docs/reference/world-model.md, "Model mismatches").
//
// The host's models are built on the nominal cell: perception inverts the renderer's
// coverage law and takes the floor colour it was configured with, the board is
// commissioned with the pan's nominal dynamics, the motion primitives use the cell file's
// scoop. A mismatch changes only the world (WorldConfig: its camera, scale and scoop), never
// the host: the host keeps its nominal assumptions while the world behaves differently, as a
// real cell does. Each mismatch is a plain world setting; this table names a few of them.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "granular/world/world.hpp"

namespace granular::world {

struct Mismatch {
  std::string_view name;         ///< e.g. "pan-off"
  std::string_view description;  ///< one line: what differs and by how much
  /// Changes `config` (the world built from the nominal cell) the named way.
  void (*apply)(WorldConfig& config);
};

/// The name that stands for every mismatch.
inline constexpr std::string_view kAllMismatches = "all";

/// Every mismatch, in a fixed order: coverage-curve, floor-colour, uneven-light, glare,
/// camera-gain, camera-lens, pan-off, scale-drift, scoop-geometry.
[[nodiscard]] std::span<const Mismatch> mismatches();

/// The table's entries for `names`, in the table's order, each once; "all" stands for every
/// one. Throws granular::UsageError for an unknown name, naming it and listing the valid ones.
[[nodiscard]] std::vector<const Mismatch*> resolve_mismatches(
    const std::vector<std::string>& names);

/// Applies the named mismatches (resolve_mismatches) to `config`. No names: no change.
/// Throws granular::UsageError as resolve_mismatches.
void apply_mismatches(WorldConfig& config, const std::vector<std::string>& names);

}  // namespace granular::world
