#pragma once
// Mass map: how the scale's mass is spread over the floor, from a segmentation.
#include <opencv2/core.hpp>

#include <string_view>

#include "granular/perception/calibration.hpp"
#include "granular/perception/segmentation.hpp"

namespace granular::perception {

/// Which model turns the segmentation and the scale's mass into a mass per pixel.
///  - uniform_height (the paper's, the default): every covered pixel holds the same height
///    h = mass / (density * covered area). Needs nothing but the mask and the mass, and is
///    unbiased for the even layers and flat patches of the 1000-3000 mg edge cases.
///  - intensity_thickness: inverts the renderer's coverage law alpha = 1 - exp(-h / h0):
///    h ~ -ln(1 - alpha) from the per-pixel coverage estimate, then scaled so the map sums
///    to the scale's mass. Sees thin edges as thin, but saturates at a few h0 (about
///    0.5 mm for sand, far below a pile's height), needs h0 per material and is darkened by
///    shadows; so it is not the default (see README for the comparison).
enum class MassModel { uniform_height, intensity_thickness };
std::string_view to_string(MassModel model);

struct MassMapOptions {
  MassModel model = MassModel::uniform_height;
  /// Coverage saturation used by intensity_thickness: alpha is clamped to 1 - exp(-max/h0)
  /// i.e. a height of at most `max_height_over_h0` h0.
  double max_height_over_h0 = 4.0;
};

struct MassMap {
  cv::Mat mass_mg;             ///< CV_32F, mass per pixel (0 off the material)
  double total_mass_mg = 0.0;  ///< sums to the scale's mass (0 if nothing is covered)
  /// Uniform-height thickness h = mass / (density * covered area), mm (0 if uncovered).
  double uniform_height_mm = 0.0;
  /// Covered area of the whole floor (Segmentation::estimated_covered_pixels), mm^2. The
  /// map itself spreads the mass over the pixels found (it sums to the scale mass).
  double covered_area_mm2 = 0.0;
  MassModel model = MassModel::uniform_height;
};

/// Builds the mass map. Preconditions: mass_mg >= 0 and density_mg_per_mm3 > 0, finite
/// (throws granular::UsageError otherwise); segmentation from segment_material with the same
/// calibration. With no covered pixel the map is all zero (mass present but not seen is the
/// caller's to judge: Analysis reports it).
MassMap build_mass_map(const Segmentation& segmentation, const Calibration& calibration,
                       double mass_mg, double density_mg_per_mm3,
                       const MassMapOptions& options = {});

}  // namespace granular::perception
