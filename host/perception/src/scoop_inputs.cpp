// The seen inputs of a scoop path from the mass map: the band's mass, the lip's height, the
// length in material.
#include "granular/perception/scoop_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "granular/common/errors.hpp"

namespace granular::perception {

ScoopInputs scoop_inputs(const MassMap& mass_map, const Calibration& calibration,
                         cv::Point2d from_mm, cv::Point2d to_mm, double density_mg_per_mm3,
                         const ScoopInputOptions& options) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(density_mg_per_mm3) || !positive(options.scoop_width_mm) ||
      !positive(options.lip_window_mm) || !positive(options.min_height_mm))
    throw UsageError("scoop inputs: density and options must be positive and finite");
  ScoopInputs out;
  const cv::Point2d d = to_mm - from_mm;
  const double length_mm = cv::norm(d);
  if (!(length_mm > 0.0) || mass_map.mass_mg.empty()) return out;
  const cv::Point2d along = d / length_mm;
  const double half_width_mm = 0.5 * options.scoop_width_mm;
  // The band in 1 mm slices along the path: the mass of each slice.
  const auto slices = static_cast<std::size_t>(std::ceil(length_mm));
  std::vector<double> slice_mg(slices, 0.0);
  double lip_mg = 0.0;
  for (int r = 0; r < mass_map.mass_mg.rows; ++r) {
    const float* p = mass_map.mass_mg.ptr<float>(r);
    for (int c = 0; c < mass_map.mass_mg.cols; ++c) {
      if (!(p[c] > 0.0F)) continue;
      const cv::Point2d rel = calibration.to_mm({double(c), double(r)}) - from_mm;
      const double t = rel.dot(along);
      const double lateral = std::abs(rel.x * along.y - rel.y * along.x);
      if (t < 0.0 || t > length_mm || lateral > half_width_mm) continue;
      out.swept_mg += p[c];
      slice_mg[std::min(slices - 1, static_cast<std::size_t>(t))] += p[c];
      if (t < options.lip_window_mm) lip_mg += p[c];
    }
  }
  const double lip_window_mm = std::min(options.lip_window_mm, length_mm);
  out.lip_height_mm = lip_mg / (density_mg_per_mm3 * options.scoop_width_mm * lip_window_mm);
  for (std::size_t i = 0; i < slices; ++i) {
    const double slice_length_mm = std::min(1.0, length_mm - static_cast<double>(i));
    const double height_mm =
        slice_mg[i] / (density_mg_per_mm3 * options.scoop_width_mm * slice_length_mm);
    if (height_mm > options.min_height_mm) out.path_in_material_mm += slice_length_mm;
  }
  return out;
}

}  // namespace granular::perception
