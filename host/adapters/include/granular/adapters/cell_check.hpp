#pragma once
// `granular cell check`: plans every primitive the method can use at a cell file's
// containers, offline (nothing moves), and reports each problem with the cell-file key
// to change.
#include <string>
#include <vector>

#include "granular/supervisor/cell_config.hpp"

namespace granular::adapters {

struct CellCheckLine {
  bool ok = true;      ///< false: a problem the cell file must fix
  std::string motion;  ///< "home", "scoop toward 45 deg", "transfer to the target", ...
  std::string detail;  ///< duration, wrist margin, keep-out clearance; or what fails
  std::string key;     ///< the cell-file key to change (problems only)
};

struct CellCheckSettings {
  /// A trajectory whose |joint 5| comes closer than this to 0 (the wrist singularity) is a
  /// problem: the arm would flip its wrist or lose accuracy there.
  double wrist_margin_deg = 5.0;
  /// Directions (deg, about the source's centre) of the scoops and pile strokes planned.
  int directions = 8;
};

/// Plans, from the home pose above the source: home; a scoop and a pile stroke toward each
/// direction (the method chooses among directions, so a few that fail are noted and only
/// all failing is a problem); bulk pours at the smallest and largest angle; shakes; the
/// transfer to the target and back; the crash recovery's empty into the source. Each
/// trajectory is checked for the joint position and speed limits at the cell's speed
/// scale, the wrist singularity margin and the keep-out boxes. Throws UsageError when the
/// primitive settings cannot be read.
[[nodiscard]] std::vector<CellCheckLine> check_cell(const supervisor::CellConfig& cell,
                                                    const CellCheckSettings& settings = {});

}  // namespace granular::adapters
