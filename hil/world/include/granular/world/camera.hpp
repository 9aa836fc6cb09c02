#pragma once
// Top-down camera over the source container: renders the height field as an 8-bit BGR
// image following the camera convention of docs/common interfaces: pixel (u right, v
// down), container x = (u - cu) * mm_per_px, y = -(v - cv) * mm_per_px. The container
// floor is dark, the rim a lighter grey with a glare, the table mid-grey; material colour
// from the preset, mixed with the floor by alpha = 1 - exp(-h / h0), brighter where thicker
// and shaded by the surface slope; a lighting gradient and Gaussian pixel noise on top.
// The scoop is not drawn (images are taken with the scoop away from the container).
//
// Beyond that nominal camera, CameraConfig can make the image depart from what the host's
// perception assumes (the world mismatches of mismatch.hpp): another floor colour, another
// coverage law, vignetting and an off-centre lamp, a specular glare spot, a camera gain.
// Their defaults are the nominal camera, bit for bit.
//
// The camera's own geometry (its lens and how it is turned) is the world's too: the host
// learns it only by calibrating on a chessboard (`granular camera calibrate`), never from
// these settings. A raw pixel (u, v) goes through the inverse of the lens distortion
// (OpenCV's radial-tangential model k1, k2, p1, p2, k3 about the principal point, with
// focal length focal_px) to an ideal pixel (u', v'); the container point it sees is
//   [x, y] = mm_per_px * R(rotation_deg) * [u' - centre_u_px, -(v' - centre_v_px)],
// mm_per_px = container radius / inner_radius_px, R a turn counter-clockwise seen from above.
// Zero distortion and rotation (the defaults) give the nominal camera, bit for bit.
#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "granular/world/height_field.hpp"
#include "granular/world/material.hpp"

namespace granular::world {

struct CameraConfig {
  int width_px = 640;
  int height_px = 480;
  double centre_u_px = 320.0;
  double centre_v_px = 240.0;
  double inner_radius_px = 200.0;  ///< the container's inner radius in the image
  double rim_width_px = 14.0;
  double noise_sd = 3.0;   ///< Gaussian pixel noise (8-bit levels)
  double gradient = 0.12;  ///< relative brightness change across the image

  // ---- Departures from the nominal camera (defaults: none; see mismatch.hpp) -------------
  /// Colour of the bare container floor under the reference light (BGR, 8-bit levels).
  std::array<double, 3> floor_bgr{45.0, 40.0, 38.0};
  /// Coverage law. 0: alpha = 1 - exp(-h / h0) (Beer-Lambert through a layer of uniform
  /// thickness h; what perception inverts). n > 0: alpha = 1 - (1 + h / (n h0))^-n, the
  /// same law averaged over a local thickness that is Gamma distributed with shape n about
  /// its mean h (a patchy layer: gaps between grain clusters keep showing the floor).
  /// Equal slope at h = 0; n -> infinity gives back the exponential.
  double coverage_gamma_shape = 0.0;
  /// Natural vignetting (cos^4 law): the fraction of the brightness lost at the image
  /// corners, relative to the optical centre (the image centre). 0: none; < 1.
  double vignetting_corner_loss = 0.0;
  /// A point lamp above the image plane at (lamp_u_px, lamp_v_px), lamp_height_px above
  /// it: the irradiance (lamp_height / distance)^3, relative to its value at the container
  /// centre, multiplies the light. lamp_height_px 0: no lamp (the nominal diffuse light).
  double lamp_u_px = 0.0;
  double lamp_v_px = 0.0;
  double lamp_height_px = 0.0;
  /// A specular glare: white light added to every channel, glare_peak_levels (8-bit levels)
  /// at (glare_u_px, glare_v_px), a Gaussian of standard deviation glare_radius_px; the
  /// core saturates at 255. glare_peak_levels 0: none.
  double glare_peak_levels = 0.0;
  double glare_u_px = 0.0;
  double glare_v_px = 0.0;
  double glare_radius_px = 20.0;
  /// Gain (exposure) of the camera: every pixel, noise included, times this before the
  /// 8-bit rounding and saturation. 1: nominal.
  double exposure_gain = 1.0;

  // ---- The camera's geometry (defaults: the nominal, aligned, distortion-free camera) -----
  /// The direction of the image's u axis (right) in the container frame, counter-clockwise
  /// from +x seen from above (the image's up, -v, is 90 deg further on).
  double rotation_deg = 0.0;
  /// Focal length (px) that normalises the distortion: normalised x = (u' - cx) / focal_px.
  double focal_px = 640.0;
  /// The principal point (the distortion's centre); NaN: the container's centre pixel.
  double principal_u_px = std::numeric_limits<double>::quiet_NaN();
  double principal_v_px = std::numeric_limits<double>::quiet_NaN();
  /// Lens distortion, OpenCV's order: k1, k2, p1, p2, k3 (ideal -> distorted).
  std::array<double, 5> distortion{0.0, 0.0, 0.0, 0.0, 0.0};

  /// Whether the geometry differs from the aligned, distortion-free camera.
  [[nodiscard]] bool has_lens_model() const;
  /// The ideal (undistorted) pixel of a raw pixel: the lens distortion inverted by
  /// fixed-point iteration (to 1e-6 px).
  [[nodiscard]] cv::Point2d undistort_px(cv::Point2d raw_px) const;
  /// The raw pixel of an ideal pixel (the distortion applied).
  [[nodiscard]] cv::Point2d distort_px(cv::Point2d ideal_px) const;
  /// The container-plane point (container frame, mm) a raw pixel sees, for a container of
  /// inner radius `radius_mm`.
  [[nodiscard]] cv::Point2d raw_px_to_mm(cv::Point2d raw_px, double radius_mm) const;

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// A printed chessboard laid flat on the source container's plane, for camera calibration:
/// `cols` x `rows` inner corners, squares of `square_mm`, its rows of corners along the
/// container's +x turned by `angle_deg`, its centre at `centre_mm` (container frame); white
/// squares at the corners and a white margin of one square around it.
struct ChessboardPose {
  int cols = 9;
  int rows = 6;
  double square_mm = 6.0;
  cv::Point2d centre_mm{0.0, 0.0};
  double angle_deg = 0.0;
};

/// The image of a chessboard on the container plane through `camera` (its geometry, its
/// lighting gradient and noise; supersampled 3x3 per pixel); around it the table.
/// `radius_mm` is the container's inner radius (sets the camera's scale).
/// Throws std::invalid_argument for a bad camera or board.
cv::Mat render_chessboard_bgr(const CameraConfig& camera, double radius_mm,
                              const ChessboardPose& board, std::uint64_t noise_seed);

/// Renders frames of one container geometry fast: the pixel-to-cell map and the static
/// background (rim, table, lighting) are computed once at construction.
class CameraRenderer {
 public:
  /// `field` gives the geometry only (radius, cells). Throws std::invalid_argument for a
  /// bad camera config.
  CameraRenderer(const HeightField& field, const MaterialPreset& material,
                 const CameraConfig& camera);
  /// One frame of `field` (same geometry as at construction). `noise_seed` seeds the pixel
  /// noise, so the same field and seed give the same image.
  [[nodiscard]] cv::Mat render(const HeightField& field, std::uint64_t noise_seed) const;

 private:
  MaterialPreset material_;
  CameraConfig camera_;
  int cells_ = 0;
  std::vector<int> pixel_cell_;  // cell under each pixel, -1 outside the floor
  cv::Mat background_;           // CV_32FC3, lit rim and table (floor pixels unused)
  cv::Mat light_;                // CV_32FC1, the lighting gradient (vignetting, lamp)
  cv::Mat glare_;                // CV_32FC1, the glare's added levels; empty: none
};

/// Renders one frame (builds a CameraRenderer each time; use the class for many frames).
cv::Mat render_height_field_bgr(const HeightField& field, const MaterialPreset& material,
                                const CameraConfig& camera, std::uint64_t noise_seed);

}  // namespace granular::world
