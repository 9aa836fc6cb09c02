#include "granular/world/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granular::world {

void CameraConfig::validate() const {
  if (width_px < 16 || height_px < 16 || width_px > 8192 || height_px > 8192)
    throw std::invalid_argument("CameraConfig: image size must be 16..8192 px");
  if (!(inner_radius_px > 4.0))
    throw std::invalid_argument("CameraConfig: inner_radius_px must be > 4");
  if (!(rim_width_px >= 0.0))
    throw std::invalid_argument("CameraConfig: rim_width_px must be >= 0");
  if (!(noise_sd >= 0.0)) throw std::invalid_argument("CameraConfig: noise_sd must be >= 0");
  for (const double level : floor_bgr)
    if (!(level >= 0.0 && level <= 255.0))
      throw std::invalid_argument("CameraConfig: floor_bgr levels must be in [0, 255]");
  if (!(coverage_gamma_shape == 0.0 ||
        (coverage_gamma_shape >= 0.1 && coverage_gamma_shape <= 1000.0)))
    throw std::invalid_argument("CameraConfig: coverage_gamma_shape must be 0 or in [0.1, 1000]");
  if (!(vignetting_corner_loss >= 0.0 && vignetting_corner_loss <= 0.9))
    throw std::invalid_argument("CameraConfig: vignetting_corner_loss must be in [0, 0.9]");
  if (!std::isfinite(lamp_u_px) || !std::isfinite(lamp_v_px) ||
      !(lamp_height_px >= 0.0 && std::isfinite(lamp_height_px)))
    throw std::invalid_argument(
        "CameraConfig: lamp_u_px, lamp_v_px must be finite and lamp_height_px >= 0");
  if (!(glare_peak_levels >= 0.0 && glare_peak_levels <= 2000.0))
    throw std::invalid_argument("CameraConfig: glare_peak_levels must be in [0, 2000]");
  if (!std::isfinite(glare_u_px) || !std::isfinite(glare_v_px) ||
      !(glare_radius_px > 0.0 && std::isfinite(glare_radius_px)))
    throw std::invalid_argument(
        "CameraConfig: glare_u_px, glare_v_px must be finite and glare_radius_px > 0");
  if (!(exposure_gain > 0.0 && exposure_gain <= 10.0))
    throw std::invalid_argument("CameraConfig: exposure_gain must be in (0, 10]");
  if (!std::isfinite(rotation_deg) || std::abs(rotation_deg) > 180.0)
    throw std::invalid_argument("CameraConfig: rotation_deg must be in [-180, 180]");
  if (!(focal_px >= 10.0 && focal_px <= 1e5))
    throw std::invalid_argument("CameraConfig: focal_px must be in [10, 1e5]");
  if (std::isinf(principal_u_px) || std::isinf(principal_v_px))
    throw std::invalid_argument(
        "CameraConfig: principal_u_px, principal_v_px must be finite or NaN");
  for (const double k : distortion)
    if (!(std::abs(k) <= 2.0))
      throw std::invalid_argument("CameraConfig: distortion coefficients must be in [-2, 2]");
}

bool CameraConfig::has_lens_model() const {
  return rotation_deg != 0.0 ||
         std::any_of(distortion.begin(), distortion.end(), [](double k) { return k != 0.0; });
}

namespace {

struct LensCentre {
  double u = 0.0, v = 0.0;
};
LensCentre principal_point(const CameraConfig& c) {
  return {std::isnan(c.principal_u_px) ? c.centre_u_px : c.principal_u_px,
          std::isnan(c.principal_v_px) ? c.centre_v_px : c.principal_v_px};
}

// The distortion of a normalised ideal point (OpenCV's radial-tangential model).
cv::Point2d distort_normalised(const std::array<double, 5>& d, cv::Point2d p) {
  const double r2 = p.x * p.x + p.y * p.y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {p.x * radial + 2.0 * d[2] * p.x * p.y + d[3] * (r2 + 2.0 * p.x * p.x),
          p.y * radial + d[2] * (r2 + 2.0 * p.y * p.y) + 2.0 * d[3] * p.x * p.y};
}

}  // namespace

cv::Point2d CameraConfig::distort_px(cv::Point2d ideal_px) const {
  const LensCentre c = principal_point(*this);
  const cv::Point2d n = distort_normalised(
      distortion, {(ideal_px.x - c.u) / focal_px, (ideal_px.y - c.v) / focal_px});
  return {c.u + focal_px * n.x, c.v + focal_px * n.y};
}

cv::Point2d CameraConfig::undistort_px(cv::Point2d raw_px) const {
  const LensCentre c = principal_point(*this);
  const cv::Point2d target{(raw_px.x - c.u) / focal_px, (raw_px.y - c.v) / focal_px};
  // Newton-free fixed point: p <- p + (target - distort(p)); converges for the mild
  // distortions of a real lens inside its image.
  cv::Point2d p = target;
  for (int i = 0; i < 100; ++i) {
    const cv::Point2d step = target - distort_normalised(distortion, p);
    p += step;
    if (std::abs(step.x) + std::abs(step.y) < 1e-6 / focal_px) break;
  }
  return {c.u + focal_px * p.x, c.v + focal_px * p.y};
}

cv::Point2d CameraConfig::raw_px_to_mm(cv::Point2d raw_px, double radius_mm) const {
  const cv::Point2d ideal = undistort_px(raw_px);
  const double gu = ideal.x - centre_u_px, gv = ideal.y - centre_v_px;
  const double a = rotation_deg * std::numbers::pi / 180.0;
  const double mm_per_px = radius_mm / inner_radius_px;
  return {mm_per_px * (std::cos(a) * gu + std::sin(a) * gv),
          mm_per_px * (std::sin(a) * gu - std::cos(a) * gv)};
}

namespace {
constexpr float kTableBgr[3] = {112.0f, 110.0f, 104.0f};
constexpr float kRimLevel = 150.0f;
}  // namespace

CameraRenderer::CameraRenderer(const HeightField& field, const MaterialPreset& material,
                               const CameraConfig& cam)
    : material_(material), camera_(cam) {
  cam.validate();
  cells_ = field.cells_per_side();
  const double mm_per_px = field.radius_mm() / cam.inner_radius_px;
  pixel_cell_.assign(
      static_cast<std::size_t>(cam.width_px) * static_cast<std::size_t>(cam.height_px), -1);
  background_ = cv::Mat(cam.height_px, cam.width_px, CV_32FC3);
  light_ = cv::Mat(cam.height_px, cam.width_px, CV_32FC1);
  // Vignetting: cos^4 of the angle off the optical axis, tan = r / f, with f such that the
  // corners lose vignetting_corner_loss.
  const double half_w = 0.5 * cam.width_px, half_h = 0.5 * cam.height_px;
  const double corner2 = half_w * half_w + half_h * half_h;
  const double focal2 = cam.vignetting_corner_loss > 0.0
                            ? corner2 / (1.0 / std::sqrt(1.0 - cam.vignetting_corner_loss) - 1.0)
                            : 0.0;
  // The lamp: irradiance (H / d)^3 (inverse square times the cosine of incidence),
  // relative to the container centre's.
  auto lamp = [&cam](double u_px, double v_px) {
    const double du = u_px - cam.lamp_u_px, dv = v_px - cam.lamp_v_px;
    return std::pow(
        cam.lamp_height_px / std::sqrt(du * du + dv * dv + cam.lamp_height_px * cam.lamp_height_px),
        3.0);
  };
  const double lamp_centre =
      cam.lamp_height_px > 0.0 ? lamp(cam.centre_u_px, cam.centre_v_px) : 1.0;
  if (cam.glare_peak_levels > 0.0) glare_ = cv::Mat(cam.height_px, cam.width_px, CV_32FC1);
  const cv::Vec3f floor_bgr(static_cast<float>(cam.floor_bgr[0]),
                            static_cast<float>(cam.floor_bgr[1]),
                            static_cast<float>(cam.floor_bgr[2]));
  const bool lens = cam.has_lens_model();
  const double turn = cam.rotation_deg * std::numbers::pi / 180.0;
  const double cos_turn = std::cos(turn), sin_turn = std::sin(turn);
  for (int v = 0; v < cam.height_px; ++v) {
    auto* bg = background_.ptr<cv::Vec3f>(v);
    auto* li = light_.ptr<float>(v);
    for (int u = 0; u < cam.width_px; ++u) {
      const double du = u - cam.centre_u_px, dv = v - cam.centre_v_px;
      // Where the pixel looks, in container axes (px): the nominal camera sees (du, -dv).
      double x_px = du, y_px = -dv, r_px = std::hypot(du, dv);
      if (lens) {
        const cv::Point2d ideal =
            cam.undistort_px({static_cast<double>(u), static_cast<double>(v)});
        const double gu = ideal.x - cam.centre_u_px, gv = ideal.y - cam.centre_v_px;
        x_px = cos_turn * gu + sin_turn * gv;
        y_px = sin_turn * gu - cos_turn * gv;
        r_px = std::hypot(gu, gv);
      }
      double light = 1.0 + cam.gradient * (-(du / cam.width_px) - 0.5 * (dv / cam.height_px));
      if (focal2 > 0.0) {
        const double ou = u - half_w, ov = v - half_h;
        const double t = 1.0 + (ou * ou + ov * ov) / focal2;
        light /= t * t;
      }
      if (cam.lamp_height_px > 0.0) light *= lamp(u, v) / lamp_centre;
      li[u] = static_cast<float>(light);
      if (!glare_.empty()) {
        const double gu = u - cam.glare_u_px, gv = v - cam.glare_v_px;
        glare_.ptr<float>(v)[u] = static_cast<float>(
            cam.glare_peak_levels *
            std::exp(-(gu * gu + gv * gv) / (2.0 * cam.glare_radius_px * cam.glare_radius_px)));
      }
      if (r_px <= cam.inner_radius_px) {
        const auto c = field.cell_at(x_px * mm_per_px, y_px * mm_per_px);
        // Floor pixels whose point falls in an edge cell outside the field: bare floor.
        pixel_cell_[static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width_px) +
                    static_cast<std::size_t>(u)] = c ? *c : -2;
        bg[u] = floor_bgr;
      } else if (r_px <= cam.inner_radius_px + cam.rim_width_px) {
        // The rim, with a glare on the side toward the light (upper left).
        const double glare = std::max(0.0, (-x_px + y_px) / (r_px * std::numbers::sqrt2));
        const auto level =
            static_cast<float>(static_cast<double>(kRimLevel) + 60.0 * std::pow(glare, 8.0));
        bg[u] = cv::Vec3f(level, level, level);
      } else {
        bg[u] = cv::Vec3f(kTableBgr[0], kTableBgr[1], kTableBgr[2]);
      }
    }
  }
}

cv::Mat CameraRenderer::render(const HeightField& field, std::uint64_t noise_seed) const {
  if (field.cells_per_side() != cells_)
    throw std::invalid_argument("CameraRenderer: field geometry changed");
  // Colour of every cell: coverage alpha, thickness brightness, slope shading.
  const int n = cells_;
  const double cell = field.cell_mm();
  std::vector<cv::Vec3f> colour(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  auto h_at = [&](int ix, int iy) {
    ix = std::clamp(ix, 0, n - 1);
    iy = std::clamp(iy, 0, n - 1);
    return field.inside(ix, iy) ? field.height_mm(field.index(ix, iy)) : 0.0;
  };
  const double lx = -0.6, ly = 0.6;  // light from the upper left (container frame)
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      if (!field.inside(ix, iy)) continue;
      const double h = field.height_mm(field.index(ix, iy));
      const double shape = camera_.coverage_gamma_shape;
      const double alpha = shape > 0.0
                               ? 1.0 - std::pow(1.0 + h / (shape * material_.camera_h0_mm), -shape)
                               : 1.0 - std::exp(-h / material_.camera_h0_mm);
      const double gx = (h_at(ix + 1, iy) - h_at(ix - 1, iy)) / (2 * cell);
      const double gy = (h_at(ix, iy + 1) - h_at(ix, iy - 1)) / (2 * cell);
      const double shade = std::clamp(1.0 + 0.35 * (lx * gx + ly * gy) * alpha, 0.7, 1.3);
      const double thick = 0.85 + 0.15 * std::min(1.0, h / 2.0);
      cv::Vec3f c;
      for (int k = 0; k < 3; ++k)
        c[k] = static_cast<float>(alpha * material_.colour_bgr[static_cast<std::size_t>(k)] *
                                      thick * shade +
                                  (1.0 - alpha) * camera_.floor_bgr[static_cast<std::size_t>(k)]);
      colour[static_cast<std::size_t>(field.index(ix, iy))] = c;
    }
  cv::Mat img(camera_.height_px, camera_.width_px, CV_32FC3);
  for (int v = 0; v < camera_.height_px; ++v) {
    const auto* bg = background_.ptr<cv::Vec3f>(v);
    const auto* li = light_.ptr<float>(v);
    auto* out = img.ptr<cv::Vec3f>(v);
    const int* pc = pixel_cell_.data() +
                    static_cast<std::size_t>(v) * static_cast<std::size_t>(camera_.width_px);
    for (int u = 0; u < camera_.width_px; ++u) {
      const cv::Vec3f& base = pc[u] >= 0 ? colour[static_cast<std::size_t>(pc[u])] : bg[u];
      out[u] = base * li[u];
    }
    if (!glare_.empty()) {
      const auto* gl = glare_.ptr<float>(v);
      for (int u = 0; u < camera_.width_px; ++u) out[u] += cv::Vec3f(gl[u], gl[u], gl[u]);
    }
  }
  if (camera_.noise_sd > 0.0) {
    cv::Mat noise(img.size(), CV_32FC3);
    cv::RNG rng(noise_seed ^ 0xca3e4aull);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, camera_.noise_sd);
    img += noise;
  }
  if (camera_.exposure_gain != 1.0) img *= camera_.exposure_gain;
  cv::Mat bgr;
  img.convertTo(bgr, CV_8UC3);  // rounds and saturates to 0..255
  return bgr;
}

cv::Mat render_chessboard_bgr(const CameraConfig& cam, double radius_mm,
                              const ChessboardPose& board, std::uint64_t noise_seed) {
  cam.validate();
  if (board.cols < 2 || board.rows < 2 || board.cols > 64 || board.rows > 64)
    throw std::invalid_argument("chessboard: 2..64 inner corners each way");
  if (!(board.square_mm > 0.0 && std::isfinite(board.square_mm)))
    throw std::invalid_argument("chessboard: square_mm must be > 0");
  if (!(radius_mm > 0.0)) throw std::invalid_argument("chessboard: radius_mm must be > 0");
  constexpr int kSub = 3;
  constexpr double kBlack = 35.0, kWhite = 205.0;
  const double s = board.square_mm;
  const double width_mm = (board.cols + 1) * s, height_mm = (board.rows + 1) * s;
  const double a = board.angle_deg * std::numbers::pi / 180.0;
  const double ca = std::cos(a), sa = std::sin(a);
  cv::Mat img(cam.height_px, cam.width_px, CV_32FC3);
  for (int v = 0; v < cam.height_px; ++v) {
    auto* out = img.ptr<cv::Vec3f>(v);
    for (int u = 0; u < cam.width_px; ++u) {
      double grey = 0.0;
      int table = 0;
      for (int i = 0; i < kSub; ++i)
        for (int j = 0; j < kSub; ++j) {
          const cv::Point2d p =
              cam.raw_px_to_mm({u + (i + 0.5) / kSub - 0.5, v + (j + 0.5) / kSub - 0.5}, radius_mm);
          const cv::Point2d d = p - board.centre_mm;
          const double bx = ca * d.x + sa * d.y + 0.5 * width_mm;
          const double by = -sa * d.x + ca * d.y + 0.5 * height_mm;
          if (bx < -s || by < -s || bx > width_mm + s || by > height_mm + s) {
            ++table;
          } else if (bx < 0 || by < 0 || bx >= width_mm || by >= height_mm) {
            grey += kWhite;
          } else {
            const auto sx = static_cast<long>(std::floor(bx / s));
            const auto sy = static_cast<long>(std::floor(by / s));
            grey += ((sx + sy) % 2 == 0) ? kBlack : kWhite;
          }
        }
      const double n = kSub * kSub;
      cv::Vec3f c(static_cast<float>(grey / n), static_cast<float>(grey / n),
                  static_cast<float>(grey / n));
      c += cv::Vec3f(kTableBgr[0], kTableBgr[1], kTableBgr[2]) * static_cast<float>(table / n);
      const double du = u - cam.centre_u_px, dv = v - cam.centre_v_px;
      const double light = 1.0 + cam.gradient * (-(du / cam.width_px) - 0.5 * (dv / cam.height_px));
      out[u] = c * static_cast<float>(light);
    }
  }
  if (cam.noise_sd > 0.0) {
    cv::Mat noise(img.size(), CV_32FC3);
    cv::RNG rng(noise_seed ^ 0xb0a2dull);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, cam.noise_sd);
    img += noise;
  }
  if (cam.exposure_gain != 1.0) img *= cam.exposure_gain;
  cv::Mat bgr;
  img.convertTo(bgr, CV_8UC3);
  return bgr;
}

cv::Mat render_height_field_bgr(const HeightField& field, const MaterialPreset& material,
                                const CameraConfig& camera, std::uint64_t noise_seed) {
  return CameraRenderer(field, material, camera).render(field, noise_seed);
}

}  // namespace granular::world
