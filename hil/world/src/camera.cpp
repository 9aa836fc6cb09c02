#include "granular/world/camera.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granular::world {

void CameraConfig::validate() const {
  if (width_px < 16 || height_px < 16 || width_px > 8192 || height_px > 8192)
    throw std::invalid_argument("CameraConfig: image size must be 16..8192 px");
  if (!(inner_radius_px > 4.0)) throw std::invalid_argument("CameraConfig: inner_radius_px must be > 4");
  if (!(rim_width_px >= 0.0)) throw std::invalid_argument("CameraConfig: rim_width_px must be >= 0");
  if (!(noise_sd >= 0.0)) throw std::invalid_argument("CameraConfig: noise_sd must be >= 0");
}

cv::Mat render_height_field_bgr(const HeightField& field, const MaterialPreset& material,
                                const CameraConfig& cam, std::uint64_t noise_seed) {
  cam.validate();
  const double mm_per_px = field.radius_mm() / cam.inner_radius_px;
  const double floor_bgr[3] = {45.0, 40.0, 38.0};
  const double table_bgr[3] = {112.0, 110.0, 104.0};
  const double rim_level = 150.0;
  cv::Mat img(cam.height_px, cam.width_px, CV_8UC3);
  std::mt19937_64 rng(noise_seed ^ 0xca3e4aull);
  std::normal_distribution<double> noise(0.0, cam.noise_sd);
  const double lx = -0.6, ly = 0.6;  // light from the upper left (container frame)
  for (int v = 0; v < cam.height_px; ++v) {
    auto* row = img.ptr<cv::Vec3b>(v);
    for (int u = 0; u < cam.width_px; ++u) {
      const double du = u - cam.centre_u_px, dv = v - cam.centre_v_px;
      const double r_px = std::hypot(du, dv);
      const double light = 1.0 + cam.gradient * (-(du / cam.width_px) - 0.5 * (dv / cam.height_px));
      double bgr[3];
      if (r_px <= cam.inner_radius_px) {
        const double x = du * mm_per_px, y = -dv * mm_per_px;
        const double h = field.height_at_mm(x, y);
        const double alpha = 1.0 - std::exp(-h / material.camera_h0_mm);
        // Slope shading from central differences of the field (one cell apart).
        const double c = field.cell_mm();
        const double gx = (field.height_at_mm(x + c, y) - field.height_at_mm(x - c, y)) / (2 * c);
        const double gy = (field.height_at_mm(x, y + c) - field.height_at_mm(x, y - c)) / (2 * c);
        const double shade = std::clamp(1.0 + 0.35 * (lx * gx + ly * gy) * alpha, 0.7, 1.3);
        const double thick = 0.85 + 0.15 * std::min(1.0, h / 2.0);
        for (int k = 0; k < 3; ++k)
          bgr[k] = (alpha * material.colour_bgr[static_cast<std::size_t>(k)] * thick * shade +
                    (1.0 - alpha) * floor_bgr[k]);
      } else if (r_px <= cam.inner_radius_px + cam.rim_width_px) {
        // Rim with a glare towards the light.
        const double glare = std::max(0.0, (-du + dv * -1.0) / (r_px * std::numbers::sqrt2));
        const double level = rim_level + 60.0 * std::pow(glare, 8.0);
        bgr[0] = bgr[1] = bgr[2] = level;
      } else {
        for (int k = 0; k < 3; ++k) bgr[k] = table_bgr[k];
      }
      for (int k = 0; k < 3; ++k) {
        const double val = bgr[k] * light + (cam.noise_sd > 0.0 ? noise(rng) : 0.0);
        row[u][k] = static_cast<std::uint8_t>(std::clamp(std::lround(val), 0L, 255L));
      }
    }
  }
  return img;
}

}  // namespace granular::world
