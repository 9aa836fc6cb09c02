// Mass map: uniform height (the paper's) or inverted coverage law.
#include "granular/perception/mass_map.hpp"

#include <fmt/format.h>

#include <cmath>

#include "granular/common/errors.hpp"

namespace granular::perception {

std::string_view to_string(MassModel model) {
  return model == MassModel::uniform_height ? "uniform_height" : "intensity_thickness";
}

MassMap build_mass_map(const Segmentation& segmentation, const Calibration& calibration,
                       double mass_mg, double density_mg_per_mm3, const MassMapOptions& options) {
  if (!std::isfinite(mass_mg) || mass_mg < 0.0) {
    throw UsageError(fmt::format("mass must be a finite value >= 0 mg (got {})", mass_mg));
  }
  if (!std::isfinite(density_mg_per_mm3) || density_mg_per_mm3 <= 0.0) {
    throw UsageError(fmt::format("density must be > 0 mg/mm^3 (got {})", density_mg_per_mm3));
  }
  if (!(options.max_height_over_h0 > 0.0)) throw UsageError("max_height_over_h0 must be > 0");
  MassMap map;
  map.model = options.model;
  map.mass_mg = cv::Mat::zeros(segmentation.material_mask.size(), CV_32F);
  const double pixel_area_mm2 = calibration.mm_per_px * calibration.mm_per_px;
  map.covered_area_mm2 = segmentation.estimated_covered_pixels * pixel_area_mm2;
  if (segmentation.material_pixels == 0) return map;
  map.uniform_height_mm = mass_mg / (density_mg_per_mm3 * map.covered_area_mm2);

  if (options.model == MassModel::uniform_height) {
    const double per_pixel = mass_mg / segmentation.material_pixels;
    map.mass_mg.setTo(cv::Scalar(per_pixel), segmentation.material_mask);
  } else {
    const double max_alpha = 1.0 - std::exp(-options.max_height_over_h0);
    double total = 0.0;
    for (int r = 0; r < map.mass_mg.rows; ++r) {
      const auto* m = segmentation.material_mask.ptr<unsigned char>(r);
      const auto* a = segmentation.coverage.ptr<float>(r);
      auto* out = map.mass_mg.ptr<float>(r);
      for (int c = 0; c < map.mass_mg.cols; ++c) {
        if (m[c] == 0) continue;
        const double alpha = std::min(static_cast<double>(a[c]), max_alpha);
        const double h_over_h0 = -std::log(1.0 - alpha);
        out[c] = static_cast<float>(h_over_h0);
        total += h_over_h0;
      }
    }
    if (total > 0.0) map.mass_mg *= mass_mg / total;
  }
  map.total_mass_mg = cv::sum(map.mass_mg)[0];
  return map;
}

}  // namespace granular::perception
