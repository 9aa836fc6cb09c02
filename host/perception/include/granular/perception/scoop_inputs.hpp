#pragma once
// What the camera's mass map says about one planned scoop path, before the scoop: the inputs
// of the `seen` scoop model (host/adapters). Everything here comes from the mass map (the
// camera's image and the scale's mass), nothing from the world.
#include <opencv2/core.hpp>

#include "granular/perception/calibration.hpp"
#include "granular/perception/mass_map.hpp"

namespace granular::perception {

struct ScoopInputOptions {
  double scoop_width_mm = 18.0;  ///< the swept band's width (the blade)
  /// The lip's window: the first this many mm of the path, where the lip dives in.
  double lip_window_mm = 4.0;
  /// A 1 mm slice of the band counts as material when its mean height is above this.
  double min_height_mm = 0.05;
};

/// The seen inputs of one scoop path (container frame, from -> to: the blade's travel).
struct ScoopInputs {
  /// Mass on the band the blade sweeps: the path's length x the scoop's width, mg.
  double swept_mg = 0.0;
  /// Mean material height under the lip's window at the path's start, mm (mass over
  /// density x the window's area).
  double lip_height_mm = 0.0;
  /// Length of the path (1 mm slices of the band) whose mean height is above min_height_mm.
  double path_in_material_mm = 0.0;
};

/// The inputs of the path `from_mm` -> `to_mm` over `mass_map` (pixels of `calibration`).
/// A pile of mass M under the band gives swept_mg ~ M; a flat layer of the same mass over
/// the floor gives only the band's share of it, a lower lip height and a longer
/// path_in_material_mm. Throws granular::UsageError if density or the options are not
/// positive and finite.
ScoopInputs scoop_inputs(const MassMap& mass_map, const Calibration& calibration,
                         cv::Point2d from_mm, cv::Point2d to_mm, double density_mg_per_mm3,
                         const ScoopInputOptions& options = {});

}  // namespace granular::perception
