#pragma once
// Camera calibration: where the source container's floor is in the image and how big a
// pixel is. Image convention (docs/conventions.md, shared with the world's renderer):
// top-down BGR image, pixel (u right, v down); container frame x = (u - cu) * mm_per_px,
// y = -(v - cv) * mm_per_px, origin at the centre of the container's inner floor.
#include <opencv2/core.hpp>

#include <string_view>

namespace granular::perception {

/// Where a calibration came from (reported with every analysis).
enum class CalibrationSource { given, detected };
std::string_view to_string(CalibrationSource source);

struct Calibration {
  cv::Point2d centre_px{320.0, 240.0};  ///< (cu, cv): centre of the container's inner floor
  double radius_px = 200.0;             ///< inner radius of the container (floor edge)
  double mm_per_px = 0.1625;            ///< pixel size on the floor plane
  CalibrationSource source = CalibrationSource::given;

  /// Inner floor radius in mm (radius_px * mm_per_px).
  [[nodiscard]] double radius_mm() const { return radius_px * mm_per_px; }
  /// Pixel -> container frame (mm).
  [[nodiscard]] cv::Point2d to_mm(cv::Point2d px) const;
  /// Container frame (mm) -> pixel.
  [[nodiscard]] cv::Point2d to_px(cv::Point2d mm) const;
  /// Throws granular::UsageError if radius_px or mm_per_px is not finite and positive or the
  /// centre is not finite.
  void validate() const;
};

/// The simulated cell's default camera (conventions.md): centre (320, 240) px, inner radius
/// 200 px, 65 mm inner diameter, so 0.1625 mm/px.
Calibration default_sim_calibration();

struct DetectionOptions {
  double inner_diameter_mm = 65.0;  ///< the container's inner diameter, sets mm_per_px
  /// The inner radius is searched in [min, max] * min(width, height) / 2 pixels.
  double min_radius_fraction = 0.3;
  double max_radius_fraction = 1.0;
};

/// Finds the container automatically: cv::HoughCircles on the rim gives a first circle,
/// then the floor edge (the dark-floor to light-rim step) is located along 180 radial rays
/// and a circle is fitted to those edge points by least squares with outlier rejection
/// (material against the wall or glare on the rim spoil a few rays, not the fit).
/// mm_per_px = inner_diameter_mm / (2 * radius_px). Result has source = detected.
/// Preconditions: 8-bit BGR (or grey) image. Throws PerceptionError if the image is empty
/// or of the wrong type, or if no circle of a plausible size with a consistent floor edge
/// on at least half of the rays is found (message says which).
/// Cost: about 5-10 ms at 640x480.
Calibration detect_container(const cv::Mat& image_bgr, const DetectionOptions& options = {});

}  // namespace granular::perception
