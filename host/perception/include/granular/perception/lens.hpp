#pragma once
// The camera's model as calibrated (`granular camera calibrate`): intrinsics, lens distortion
// and the image-to-base rotation and scale on the container plane; and the rectifier that
// turns a raw frame into the top-down, base-aligned image the rest of perception assumes
// (docs/conventions.md: u right = base +x, v down = base -y, a known mm_per_px).
//
// The model: a raw pixel is undistorted (OpenCV's radial-tangential model with camera
// matrix [fx 0 cx; 0 fy cy; 0 0 1] and coefficients k1, k2, p1, p2, k3) to an ideal pixel
// (u', v'); the container-plane point it sees, relative to the container centre's ideal
// pixel (c'u, c'v), is
//   [x, y] = mm_per_px * R(rotation_deg) * [u' - c'u, -(v' - c'v)]
// with R a turn counter-clockwise seen from above.
#include <opencv2/core.hpp>

#include <array>

#include "granular/perception/calibration.hpp"

namespace granular::perception {

struct LensCalibration {
  double mm_per_px = 0.0;     ///< container-plane size of an ideal pixel
  double rotation_deg = 0.0;  ///< the image's u axis in the base frame, from +x counter-clockwise
  std::array<double, 4> camera_matrix{};  ///< fx, fy, cx, cy (px)
  std::array<double, 5> distortion{};     ///< k1, k2, p1, p2, k3
  /// Throws granular::UsageError if a value is not finite or a size not positive.
  void validate() const;
};

/// Raw frames to base-aligned top-down images. The rectified image is square, centred on the
/// source container with a margin of 30 % of its radius, at the calibration's mm_per_px.
class Rectifier {
 public:
  /// `container_centre_raw_px`: where the container's centre is in the raw image.
  /// Throws granular::UsageError for a bad calibration or diameter.
  Rectifier(const LensCalibration& lens, cv::Point2d container_centre_raw_px,
            double inner_diameter_mm);
  /// The rectified image (bilinear, edges replicated). Throws PerceptionError if empty.
  [[nodiscard]] cv::Mat rectify(const cv::Mat& raw_bgr) const;
  /// The calibration of the rectified image (centre, radius, mm_per_px; source given).
  [[nodiscard]] const Calibration& calibration() const { return calibration_; }
  /// A raw pixel to the container frame (mm), through the lens model.
  [[nodiscard]] cv::Point2d raw_px_to_mm(cv::Point2d raw_px) const;

 private:
  LensCalibration lens_;
  cv::Point2d centre_ideal_px_;
  Calibration calibration_;
  cv::Mat map_x_, map_y_;
};

}  // namespace granular::perception
