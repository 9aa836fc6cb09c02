#pragma once
// Top-down camera over the source container: renders the height field as an 8-bit BGR
// image following the camera convention of docs/common interfaces: pixel (u right, v
// down), container x = (u - cu) * mm_per_px, y = -(v - cv) * mm_per_px. The container
// floor is dark, the rim a lighter grey with a glare, the table mid-grey; material colour
// from the preset, mixed with the floor by alpha = 1 - exp(-h / h0), brighter where thicker
// and shaded by the surface slope; a lighting gradient and Gaussian pixel noise on top.
// The scoop is not drawn (images are taken with the scoop away from the container).
#include <cstdint>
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
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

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
  cv::Mat light_;                // CV_32FC1, the lighting gradient
};

/// Renders one frame (builds a CameraRenderer each time; use the class for many frames).
cv::Mat render_height_field_bgr(const HeightField& field, const MaterialPreset& material,
                                const CameraConfig& camera, std::uint64_t noise_seed);

}  // namespace granular::world
