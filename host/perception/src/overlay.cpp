// Overlay: the analysis drawn on the image, for a person to check at a glance.
#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include "granular/perception/analysis.hpp"
#include "granular/perception/errors.hpp"

namespace granular::perception {
namespace {

cv::Point to_pixel(const Calibration& c, cv::Point2d mm) {
  const cv::Point2d p = c.to_px(mm);
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

}  // namespace

cv::Mat draw_overlay(const cv::Mat& image_bgr, const Analysis& a) {
  if (image_bgr.empty() || image_bgr.type() != CV_8UC3) {
    throw PerceptionError("overlay: expected a non-empty 8-bit BGR image");
  }
  cv::Mat out = image_bgr.clone();
  const auto& c = a.calibration;
  const cv::Scalar floor_colour(255, 200, 0), usable_colour(180, 180, 180);
  const cv::Scalar material_colour(255, 0, 255), cluster_colour(0, 255, 255);
  const cv::Scalar scoop_colour(0, 220, 0), stroke_colour(0, 0, 255);
  cv::circle(out, to_pixel(c, {0, 0}), static_cast<int>(std::lround(c.radius_px)), floor_colour, 1,
             cv::LINE_AA);
  cv::circle(out, to_pixel(c, {0, 0}),
             static_cast<int>(std::lround(a.paths.usable_radius_mm / c.mm_per_px)), usable_colour,
             1, cv::LINE_AA);
  std::vector<std::vector<cv::Point>> outline;
  cv::findContours(a.segmentation.material_mask.clone(), outline, cv::RETR_LIST,
                   cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(out, outline, -1, material_colour, 1, cv::LINE_AA);
  for (size_t i = 0; i < a.clustering.clusters.size(); ++i) {
    const auto& k = a.clustering.clusters[i];
    std::vector<cv::Point> poly;
    for (const auto& p : k.contour_mm) poly.push_back(to_pixel(c, p));
    if (!poly.empty()) cv::polylines(out, poly, true, cluster_colour, 1, cv::LINE_AA);
    cv::drawMarker(out, to_pixel(c, k.centroid_mm), cluster_colour, cv::MARKER_CROSS, 10, 1);
  }
  cv::drawMarker(out, to_pixel(c, a.main_centroid_mm), scoop_colour, cv::MARKER_TILTED_CROSS, 16,
                 2);
  for (size_t i = 0; i < a.paths.strokes.size(); ++i) {
    const auto& s = a.paths.strokes[i].path;
    cv::arrowedLine(out, to_pixel(c, s.from_mm), to_pixel(c, s.to_mm), stroke_colour, 1,
                    cv::LINE_AA, 0, 0.05);
    cv::putText(out, std::to_string(i + 1), to_pixel(c, s.from_mm) + cv::Point(3, -3),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, stroke_colour, 1, cv::LINE_AA);
  }
  cv::arrowedLine(out, to_pixel(c, a.paths.scoop.from_mm), to_pixel(c, a.paths.scoop.to_mm),
                  scoop_colour, 2, cv::LINE_AA, 0, 0.15);
  cv::putText(out,
              fmt::format("score {:.2f}  covered {:.1f}%  {} strokes", a.score.score,
                          100.0 * a.covered_fraction, a.paths.strokes.size()),
              {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return out;
}

}  // namespace granular::perception
