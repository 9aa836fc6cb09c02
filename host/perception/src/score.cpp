// Distribution score: the mean height in the best scoop-sized footprint, squashed to [0, 10).
#include "granular/perception/score.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "granular/common/errors.hpp"

namespace granular::perception {

DistributionScore distribution_score(const MassMap& mass_map, const Calibration& calibration,
                                     double density_mg_per_mm3, const ScoreOptions& options) {
  if (!(density_mg_per_mm3 > 0.0) || !(options.footprint_diameter_mm > 0.0) ||
      !(options.reference_height_mm > 0.0)) {
    throw UsageError("distribution score: density, footprint and reference height must be > 0");
  }
  DistributionScore result;
  result.peak_mm = {0.0, 0.0};
  if (mass_map.mass_mg.empty() || mass_map.total_mass_mg <= 0.0) return result;

  // Work on a grid of about 0.5 mm cells (sum of mass per cell) for speed; the disk
  // average then costs a small FFT-sized filter instead of a 110 px kernel.
  const cv::Rect roi = cv::boundingRect(mass_map.mass_mg > 0.0F);
  const int factor = std::max(1, static_cast<int>(std::lround(0.5 / calibration.mm_per_px)));
  const double cell_mm = factor * calibration.mm_per_px;
  const double radius_cells = options.footprint_diameter_mm / 2.0 / cell_mm;
  const int pad = static_cast<int>(std::ceil(radius_cells)) + 1;
  const cv::Size grid(roi.width / factor + 1 + 2 * pad, roi.height / factor + 1 + 2 * pad);
  cv::Mat cells = cv::Mat::zeros(grid, CV_32F);
  for (int r = 0; r < roi.height; ++r) {
    const auto* m = mass_map.mass_mg.ptr<float>(roi.y + r) + roi.x;
    auto* row = cells.ptr<float>(r / factor + pad) + pad;
    for (int c = 0; c < roi.width; ++c) row[c / factor] += m[c];
  }
  const int k = 2 * static_cast<int>(std::ceil(radius_cells)) + 1;
  cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
  cv::circle(kernel, cv::Point(k / 2, k / 2), static_cast<int>(std::lround(radius_cells)),
             cv::Scalar(1.0), cv::FILLED, cv::LINE_8);
  const double kernel_area_mm2 = cv::sum(kernel)[0] * cell_mm * cell_mm;
  cv::Mat window_mass;
  cv::filter2D(cells, window_mass, CV_32F, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_CONSTANT);
  double best = 0.0;
  cv::Point best_at;
  cv::minMaxLoc(window_mass, nullptr, &best, nullptr, &best_at);
  result.peak_height_mm = best / (density_mg_per_mm3 * kernel_area_mm2);
  result.score = 10.0 * (1.0 - std::exp(-result.peak_height_mm / options.reference_height_mm));
  const cv::Point2d peak_px{roi.x + (best_at.x - pad + 0.5) * factor - 0.5,
                            roi.y + (best_at.y - pad + 0.5) * factor - 0.5};
  result.peak_mm = calibration.to_mm(peak_px);
  return result;
}

}  // namespace granular::perception
