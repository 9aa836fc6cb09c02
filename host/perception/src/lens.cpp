// The calibrated camera model and the rectifier (OpenCV calib3d's undistortion maps).
#include "granular/perception/lens.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "granular/common/errors.hpp"
#include "granular/perception/errors.hpp"

namespace granular::perception {
namespace {

cv::Mat camera_matrix_of(const LensCalibration& l) {
  return (cv::Mat_<double>(3, 3) << l.camera_matrix[0], 0.0, l.camera_matrix[2], 0.0,
          l.camera_matrix[1], l.camera_matrix[3], 0.0, 0.0, 1.0);
}

cv::Mat distortion_of(const LensCalibration& l) {
  return cv::Mat(1, 5, CV_64F, const_cast<double*>(l.distortion.data())).clone();
}

cv::Point2d undistort_one(const LensCalibration& l, cv::Point2d raw) {
  const cv::Mat k = camera_matrix_of(l);
  std::vector<cv::Point2d> in{raw}, out;
  cv::undistortPoints(in, out, k, distortion_of(l), cv::noArray(), k);
  return out[0];
}

}  // namespace

void LensCalibration::validate() const {
  if (!(std::isfinite(mm_per_px) && mm_per_px > 0.0))
    throw UsageError(fmt::format("camera calibration: mm_per_px must be > 0 (got {})", mm_per_px));
  if (!(std::isfinite(rotation_deg) && std::abs(rotation_deg) <= 180.0))
    throw UsageError("camera calibration: rotation_deg must be in -180..180");
  for (const double v : camera_matrix)
    if (!(std::isfinite(v) && v > 0.0))
      throw UsageError("camera calibration: camera_matrix must be fx, fy, cx, cy > 0");
  for (const double v : distortion)
    if (!std::isfinite(v)) throw UsageError("camera calibration: distortion must be finite");
}

Rectifier::Rectifier(const LensCalibration& lens, cv::Point2d container_centre_raw_px,
                     double inner_diameter_mm)
    : lens_(lens) {
  lens.validate();
  if (!(inner_diameter_mm > 0.0)) throw UsageError("rectifier: inner_diameter_mm must be > 0");
  centre_ideal_px_ = undistort_one(lens, container_centre_raw_px);
  const double radius_px = 0.5 * inner_diameter_mm / lens.mm_per_px;
  const int half = static_cast<int>(std::ceil(1.3 * radius_px));
  const int side = 2 * half;
  calibration_.centre_px = {static_cast<double>(half), static_cast<double>(half)};
  calibration_.radius_px = radius_px;
  calibration_.mm_per_px = lens.mm_per_px;
  calibration_.source = CalibrationSource::given;
  // Rectified pixel -> ideal raw pixel: a turn by rotation_deg about the container centre.
  // With d = (u_r - half, v_r - half): u' = c'u + cos d.x - sin d.y, v' = c'v + sin d.x + cos d.y.
  const double a = lens.rotation_deg * std::numbers::pi / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  const cv::Matx33d h(c, -s, centre_ideal_px_.x - c * half + s * half,  //
                      s, c, centre_ideal_px_.y - s * half - c * half,   //
                      0.0, 0.0, 1.0);
  // initUndistortRectifyMap takes a rectified pixel p to K^-1 ... as (newK R)^-1 p, then
  // distorts and projects with K: newK = I and R = H^-1 K give K^-1 H p, the ideal pixel H p.
  const cv::Matx33d k(lens.camera_matrix[0], 0.0, lens.camera_matrix[2], 0.0, lens.camera_matrix[1],
                      lens.camera_matrix[3], 0.0, 0.0, 1.0);
  const cv::Matx33d r = h.inv() * k;
  cv::initUndistortRectifyMap(cv::Mat(k), distortion_of(lens), cv::Mat(r),
                              cv::Mat::eye(3, 3, CV_64F), cv::Size(side, side), CV_32FC1, map_x_,
                              map_y_);
}

cv::Mat Rectifier::rectify(const cv::Mat& raw_bgr) const {
  if (raw_bgr.empty()) throw PerceptionError("rectifier: the frame is empty");
  cv::Mat out;
  cv::remap(raw_bgr, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

cv::Point2d Rectifier::raw_px_to_mm(cv::Point2d raw_px) const {
  const cv::Point2d ideal = undistort_one(lens_, raw_px);
  const double gu = ideal.x - centre_ideal_px_.x, gv = ideal.y - centre_ideal_px_.y;
  const double a = lens_.rotation_deg * std::numbers::pi / 180.0;
  return {lens_.mm_per_px * (std::cos(a) * gu + std::sin(a) * gv),
          lens_.mm_per_px * (std::sin(a) * gu - std::cos(a) * gv)};
}

}  // namespace granular::perception
