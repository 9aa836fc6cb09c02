// Container calibration: given values, validation and automatic rim detection.
#include "granular/perception/calibration.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "granular/common/errors.hpp"
#include "granular/perception/errors.hpp"

namespace granular::perception {

std::string_view to_string(CalibrationSource source) {
  return source == CalibrationSource::given ? "given" : "detected";
}

cv::Point2d Calibration::to_mm(cv::Point2d px) const {
  return {(px.x - centre_px.x) * mm_per_px, -(px.y - centre_px.y) * mm_per_px};
}

cv::Point2d Calibration::to_px(cv::Point2d mm) const {
  return {centre_px.x + mm.x / mm_per_px, centre_px.y - mm.y / mm_per_px};
}

void Calibration::validate() const {
  if (!std::isfinite(centre_px.x) || !std::isfinite(centre_px.y)) {
    throw UsageError("camera calibration: centre_px must be finite");
  }
  if (!std::isfinite(radius_px) || radius_px <= 0.0) {
    throw UsageError(fmt::format("camera calibration: radius_px must be > 0 (got {})", radius_px));
  }
  if (!std::isfinite(mm_per_px) || mm_per_px <= 0.0) {
    throw UsageError(fmt::format("camera calibration: mm_per_px must be > 0 (got {})", mm_per_px));
  }
}

Calibration default_sim_calibration() {
  return Calibration{{320.0, 240.0}, 200.0, 32.5 / 200.0, CalibrationSource::given};
}

namespace {

double sample_bilinear(const cv::Mat& grey, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const double fu = u - u0;
  const double fv = v - v0;
  const auto at = [&](int uu, int vv) { return static_cast<double>(grey.at<float>(vv, uu)); };
  return (1 - fu) * (1 - fv) * at(u0, v0) + fu * (1 - fv) * at(u0 + 1, v0) +
         (1 - fu) * fv * at(u0, v0 + 1) + fu * fv * at(u0 + 1, v0 + 1);
}

struct Circle {
  cv::Point2d centre;
  double radius = 0.0;
};

// Algebraic (Kasa) least-squares circle: x^2 + y^2 + D x + E y + F = 0.
bool fit_circle(const std::vector<cv::Point2d>& points, Circle& out) {
  if (points.size() < 3) return false;
  cv::Mat a(static_cast<int>(points.size()), 3, CV_64F);
  cv::Mat b(static_cast<int>(points.size()), 1, CV_64F);
  for (int i = 0; i < a.rows; ++i) {
    const auto& p = points[static_cast<size_t>(i)];
    a.at<double>(i, 0) = p.x;
    a.at<double>(i, 1) = p.y;
    a.at<double>(i, 2) = 1.0;
    b.at<double>(i, 0) = -(p.x * p.x + p.y * p.y);
  }
  cv::Mat x;
  if (!cv::solve(a, b, x, cv::DECOMP_SVD)) return false;
  const double d = x.at<double>(0);
  const double e = x.at<double>(1);
  const double f = x.at<double>(2);
  const double r2 = (d * d + e * e) / 4.0 - f;
  if (!(r2 > 0.0)) return false;
  out = {{-d / 2.0, -e / 2.0}, std::sqrt(r2)};
  return true;
}

}  // namespace

Calibration detect_container(const cv::Mat& image_bgr, const DetectionOptions& options) {
  if (image_bgr.empty()) throw PerceptionError("container detection: the image is empty");
  if (image_bgr.depth() != CV_8U || (image_bgr.channels() != 3 && image_bgr.channels() != 1)) {
    throw PerceptionError("container detection: expected an 8-bit BGR or grey image");
  }
  if (!(options.inner_diameter_mm > 0.0)) {
    throw UsageError("container detection: inner_diameter_mm must be > 0");
  }
  cv::Mat grey;
  if (image_bgr.channels() == 3) {
    cv::cvtColor(image_bgr, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image_bgr;
  }
  cv::Mat blurred;
  cv::GaussianBlur(grey, blurred, cv::Size(5, 5), 1.2);

  const double half_min = std::min(grey.cols, grey.rows) / 2.0;
  const int min_r = static_cast<int>(options.min_radius_fraction * half_min);
  const int max_r = static_cast<int>(options.max_radius_fraction * half_min * 1.1);
  // The first guess on a half-size image (4x fewer edge pixels to vote; the ray refinement
  // below restores full precision).
  cv::Mat small;
  cv::resize(blurred, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  std::vector<cv::Vec3f> circles;
  cv::HoughCircles(small, circles, cv::HOUGH_GRADIENT, 1.0, half_min / 2.0, 100.0, 40.0, min_r / 2,
                   max_r / 2 + 1);
  for (auto& c : circles) c *= 2.0F;
  if (circles.empty()) {
    throw PerceptionError(
        fmt::format("container not found: no circular rim of radius {}-{} px in the {}x{} image",
                    min_r, max_r, grey.cols, grey.rows));
  }

  // Refine on the floor edge: along rays, the strongest dark-to-light step going outward.
  cv::Mat grey_f;
  blurred.convertTo(grey_f, CV_32F);
  const cv::Point2d c0{circles[0][0], circles[0][1]};
  const double r0 = circles[0][2];
  constexpr int kRays = 180;
  constexpr double kMinStep = 12.0;  // grey levels over 2 px: a real floor/rim edge
  std::vector<cv::Point2d> edge_points;
  for (int k = 0; k < kRays; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / kRays;
    const double cu = std::cos(angle);
    const double sv = std::sin(angle);
    std::vector<double> profile;
    const double r_start = 0.7 * r0;
    const double r_end = 1.2 * r0;
    for (double r = r_start; r <= r_end; r += 1.0) {
      const double u = c0.x + r * cu;
      const double v = c0.y + r * sv;
      if (u < 0 || v < 0 || u >= grey.cols - 1 || v >= grey.rows - 1) break;
      profile.push_back(sample_bilinear(grey_f, u, v));
    }
    if (profile.size() < 8) continue;
    double best = 0.0;
    size_t best_i = 0;
    for (size_t i = 2; i + 2 < profile.size(); ++i) {
      const double step = profile[i + 1] + profile[i + 2] - profile[i - 1] - profile[i - 2];
      if (step > best) {
        best = step;
        best_i = i;
      }
    }
    if (best / 2.0 < kMinStep) continue;
    // Sub-pixel: parabola through the derivative around the peak.
    const auto deriv = [&](size_t i) { return profile[i + 1] - profile[i - 1]; };
    double offset = 0.0;
    if (best_i >= 2 && best_i + 2 < profile.size()) {
      const double dm = deriv(best_i - 1);
      const double d0 = deriv(best_i);
      const double dp = deriv(best_i + 1);
      const double denom = dm - 2 * d0 + dp;
      if (std::abs(denom) > 1e-9) offset = std::clamp(0.5 * (dm - dp) / denom, -1.0, 1.0);
    }
    const double r_edge = r_start + static_cast<double>(best_i) + offset;
    edge_points.push_back({c0.x + r_edge * cu, c0.y + r_edge * sv});
  }
  if (edge_points.size() < kRays / 2) {
    throw PerceptionError(fmt::format(
        "container not found: a circle at ({:.0f}, {:.0f}) r {:.0f} px has a floor edge on only "
        "{} of {} rays",
        c0.x, c0.y, r0, edge_points.size(), kRays));
  }
  Circle fit;
  std::vector<cv::Point2d> inliers = edge_points;
  for (int iteration = 0; iteration < 4; ++iteration) {
    if (!fit_circle(inliers, fit)) break;
    std::vector<double> residuals;
    for (const auto& p : edge_points)
      residuals.push_back(std::abs(cv::norm(p - fit.centre) - fit.radius));
    std::vector<double> sorted = residuals;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    // A real floor edge agrees to a pixel or two; never widen beyond 2.5 px.
    const double tolerance = std::clamp(3.0 * 1.4826 * sorted[sorted.size() / 2], 1.0, 2.5);
    inliers.clear();
    for (size_t i = 0; i < edge_points.size(); ++i) {
      if (residuals[i] <= tolerance) inliers.push_back(edge_points[i]);
    }
  }
  if (fit.radius <= 0.0 || inliers.size() < kRays / 2) {
    throw PerceptionError(fmt::format(
        "container not found: the floor edge is not a consistent circle ({} of {} rays agree)",
        inliers.size(), kRays));
  }
  Calibration result;
  result.centre_px = fit.centre;
  result.radius_px = fit.radius;
  result.mm_per_px = options.inner_diameter_mm / (2.0 * fit.radius);
  result.source = CalibrationSource::detected;
  return result;
}

}  // namespace granular::perception
