#pragma once
// The perception sections of a cell file (YAML). The supervisor owns the whole cell-file
// format; perception reads only these two sections and ignores the others:
//   camera:   { centre_px: [u, v], radius_px: R, mm_per_px: S }
//   material: { density_mg_per_mm3: D }
#include <filesystem>
#include <optional>

#include "granular/perception/calibration.hpp"

namespace granular::perception {

struct PerceptionCellConfig {
  std::optional<Calibration> camera;  ///< present if the file has a camera section
  std::optional<double> density_mg_per_mm3;
};

/// Reads the camera and material sections. A camera section must hold all three keys.
/// Throws granular::UsageError naming the file and the problem: unreadable file, bad YAML,
/// an unknown key in either section (the message names the key), a missing key, a value
/// of the wrong type or out of range.
PerceptionCellConfig load_perception_config(const std::filesystem::path& cell_file);

}  // namespace granular::perception
