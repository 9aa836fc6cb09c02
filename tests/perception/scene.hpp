#pragma once
// Test-only generator of top-down container images with known ground truth, following the
// camera convention of docs/conventions.md: floor BGR (45, 40, 38), rim grey 150, table
// grey 110, material colour mixed in by alpha = 1 - exp(-h / h0), a lighting gradient, a
// shadow, glare on the rim and Gaussian noise. Material is given as flat-topped shapes of
// known height, so the covered area, the mass and its centroid are known exactly.
#include <opencv2/core.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "granular/perception/calibration.hpp"

namespace granular::perception::testing {

struct Shape {
  enum class Kind { disk, rectangle } kind = Kind::disk;
  cv::Point2d centre_mm;
  double radius_mm = 5.0;          // disk
  cv::Point2d half_size_mm{5, 1};  // rectangle (axis-aligned in the container frame)
  double height_mm = 1.0;
};

struct Scene {
  cv::Size size{640, 480};
  cv::Point2d centre_px{320, 240};
  double radius_px = 200.0;
  double mm_per_px = 0.1625;
  double rim_width_px = 14.0;
  cv::Vec3d floor_bgr{45, 40, 38};
  cv::Vec3d rim_bgr{150, 150, 150};
  cv::Vec3d table_bgr{110, 110, 110};
  cv::Vec3d material_bgr{140, 180, 200};
  double h0_mm = 0.15;
  double noise_sigma = 4.0;
  double gradient = 0.25;  // illumination 1 +/- gradient across the image (left to right)
  bool shadow = true;      // a band at factor 0.55 across the lower-left of the container
  bool glare = true;       // a saturated spot on the rim
  unsigned seed = 7;
  std::vector<Shape> shapes;

  [[nodiscard]] cv::Point2d to_mm(double u, double v) const {
    return {(u - centre_px.x) * mm_per_px, -(v - centre_px.y) * mm_per_px};
  }
  [[nodiscard]] double height_at(cv::Point2d p) const {
    double h = 0.0;
    for (const auto& s : shapes) {
      const cv::Point2d d = p - s.centre_mm;
      const bool inside = s.kind == Shape::Kind::disk ? d.dot(d) <= s.radius_mm * s.radius_mm
                                                      : std::abs(d.x) <= s.half_size_mm.x &&
                                                            std::abs(d.y) <= s.half_size_mm.y;
      if (inside) h = std::max(h, s.height_mm);
    }
    return h;
  }
  [[nodiscard]] bool on_floor(double u, double v) const {
    return std::hypot(u - centre_px.x, v - centre_px.y) <= radius_px;
  }

  struct Truth {
    double covered_fraction = 0.0;
    double volume_mm3 = 0.0;
    cv::Point2d centroid_mm;  // volume (mass) centroid
  };
  [[nodiscard]] Truth truth() const {
    Truth t;
    long floor = 0, covered = 0;
    double sx = 0, sy = 0;
    const double area = mm_per_px * mm_per_px;
    for (int v = 0; v < size.height; ++v) {
      for (int u = 0; u < size.width; ++u) {
        if (!on_floor(u, v)) continue;
        ++floor;
        const cv::Point2d p = to_mm(u, v);
        const double h = height_at(p);
        if (h <= 0.0) continue;
        ++covered;
        t.volume_mm3 += h * area;
        sx += h * area * p.x;
        sy += h * area * p.y;
      }
    }
    t.covered_fraction = static_cast<double>(covered) / static_cast<double>(floor);
    if (t.volume_mm3 > 0) t.centroid_mm = {sx / t.volume_mm3, sy / t.volume_mm3};
    return t;
  }

  [[nodiscard]] cv::Mat render() const {
    cv::Mat img(size, CV_8UC3);
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, noise_sigma);
    const cv::Point2d glare_px =
        centre_px + cv::Point2d(std::cos(-0.8), std::sin(-0.8)) * (radius_px + rim_width_px / 2);
    for (int v = 0; v < size.height; ++v) {
      for (int u = 0; u < size.width; ++u) {
        const double r = std::hypot(u - centre_px.x, v - centre_px.y);
        cv::Vec3d colour;
        if (r <= radius_px) {
          const double h = height_at(to_mm(u, v));
          const double alpha = 1.0 - std::exp(-h / h0_mm);
          colour = (1.0 - alpha) * floor_bgr + alpha * material_bgr;
        } else if (r <= radius_px + rim_width_px) {
          colour = rim_bgr;
        } else {
          colour = table_bgr;
        }
        double light = 1.0 + gradient * (u - size.width / 2.0) / (size.width / 2.0);
        // Shadow: a band crossing the lower left of the container (a tool's shadow).
        if (shadow) {
          const double s = (u - centre_px.x) * 0.6 + (v - centre_px.y) * 0.8;
          const double t = (u - centre_px.x) * 0.8 - (v - centre_px.y) * 0.6;
          if (s > 20 && s < 110 && t < 40) light *= 0.55;
        }
        colour *= light;
        if (glare) {
          const double g = cv::norm(cv::Point2d(u, v) - glare_px);
          if (r > radius_px - 3.0 && g < 30)
            colour += cv::Vec3d(1, 1, 1) * 255.0 * std::exp(-g * g / 200.0);
        }
        auto& px = img.at<cv::Vec3b>(v, u);
        for (int k = 0; k < 3; ++k)
          px[k] = cv::saturate_cast<unsigned char>(colour[k] + noise(rng));
      }
    }
    return img;
  }
};

/// The calibration that matches a scene exactly (its centre, radius and scale).
inline Calibration calibration_of(const Scene& s) {
  Calibration c;
  c.centre_px = s.centre_px;
  c.radius_px = s.radius_px;
  c.mm_per_px = s.mm_per_px;
  return c;
}

}  // namespace granular::perception::testing
