#pragma once
// The perception sections of a cell file (YAML). The supervisor owns the whole cell-file
// format (host/supervisor cell_config.hpp); perception reads only these and ignores the rest:
//   camera:   { centre_px: [u, v] (or container_centre_px), radius_px: R (optional),
//               mm_per_px: S, device, width_px, height_px, exposure_ms, white_balance_k
//               (optional), calibration: {mm_per_px, rotation_deg, camera_matrix,
//               distortion, rms_px, images, calibrated_utc} (optional) }
//   material: { density_mg_per_mm3: D, name: N (not used here) }
//   source:   { inner_diameter_mm: D } (only this key is read; the section is the supervisor's)
#include <filesystem>
#include <optional>

#include <string>

#include "granular/perception/calibration.hpp"
#include "granular/perception/camera.hpp"
#include "granular/perception/lens.hpp"

namespace granular::perception {

struct PerceptionCellConfig {
  std::optional<Calibration> camera;  ///< present if the file has a camera section
  /// camera.calibration (from `granular camera calibrate`): frames are rectified with it
  /// around `camera->centre_px` (the container's centre in the raw image).
  std::optional<LensCalibration> lens;
  std::string device;  ///< camera.device, if present
  V4l2Settings v4l2;   ///< camera.width_px, height_px, exposure_ms, white_balance_k
  std::optional<double> density_mg_per_mm3;
  std::optional<double> inner_diameter_mm;  ///< source.inner_diameter_mm, if present
};

/// Reads the camera and material sections. A camera section needs a centre and mm_per_px;
/// without radius_px the radius is inner_diameter_mm / 2 / mm_per_px (source section, else
/// the default 65 mm).
/// Throws granular::UsageError naming the file and the problem: unreadable file, bad YAML,
/// an unknown key in either section (the message names the key), a missing key, a value
/// of the wrong type or out of range.
PerceptionCellConfig load_perception_config(const std::filesystem::path& cell_file);

}  // namespace granular::perception
