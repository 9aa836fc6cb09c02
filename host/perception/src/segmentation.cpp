// Segmentation: chromaticity and flattened-brightness cues, thresholds from measured noise.
#include "granular/perception/segmentation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "granular/perception/errors.hpp"

namespace granular::perception {
namespace {

// Noise of one smoothed channel relative to raw pixel noise, for the 5x5 Gaussian
// 3x3 Gaussian (sigma 0.8): sqrt(sum of squared weights) = 1 / (2 sqrt(pi) sigma).
constexpr double kSmoothedNoiseFactor = 0.353;
constexpr int kSampleStep = 3;  // subsampling for the statistics and the fit

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<long>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

double quantile_of(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<long>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[static_cast<size_t>(k)];
}

struct Sample {
  double u, v, y;
};

// Quadratic brightness surface y ~ p0 + p1 u + p2 v + p3 u^2 + p4 u v + p5 v^2 with u, v
// scaled to about [-1, 1] for conditioning.
struct Surface {
  std::array<double, 6> p{};
  double u0 = 0, v0 = 0, scale = 1;
  [[nodiscard]] double at(double u, double v) const {
    const double x = (u - u0) / scale;
    const double y = (v - v0) / scale;
    return p[0] + p[1] * x + p[2] * y + p[3] * x * x + p[4] * x * y + p[5] * y * y;
  }
};

bool fit_surface(const std::vector<const Sample*>& samples, Surface& s) {
  if (samples.size() < 50) return false;
  cv::Mat ata = cv::Mat::zeros(6, 6, CV_64F);
  cv::Mat atb = cv::Mat::zeros(6, 1, CV_64F);
  for (const Sample* sample : samples) {
    const double x = (sample->u - s.u0) / s.scale;
    const double y = (sample->v - s.v0) / s.scale;
    const std::array<double, 6> row{1.0, x, y, x * x, x * y, y * y};
    for (int i = 0; i < 6; ++i) {
      atb.at<double>(i) += row[static_cast<size_t>(i)] * sample->y;
      for (int j = 0; j < 6; ++j)
        ata.at<double>(i, j) += row[static_cast<size_t>(i)] * row[static_cast<size_t>(j)];
    }
  }
  cv::Mat p;
  if (!cv::solve(ata, atb, p, cv::DECOMP_CHOLESKY)) return false;
  for (int i = 0; i < 6; ++i) s.p[static_cast<size_t>(i)] = p.at<double>(i);
  return true;
}

// Removes 255-components smaller than min_area from mask (in place).
void drop_small_components(cv::Mat& mask, int min_area) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<unsigned char> keep(static_cast<size_t>(n), 255);
  keep[0] = 0;
  bool any = false;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < min_area) {
      keep[static_cast<size_t>(i)] = 0;
      any = true;
    }
  }
  if (!any) return;
  for (int r = 0; r < mask.rows; ++r) {
    const int* l = labels.ptr<int>(r);
    unsigned char* m = mask.ptr<unsigned char>(r);
    for (int c = 0; c < mask.cols; ++c) m[c] = keep[static_cast<size_t>(l[c])];
  }
}

}  // namespace

Segmentation segment_material(const cv::Mat& image_bgr, const Calibration& calibration,
                              const SegmentationOptions& options) {
  if (image_bgr.empty()) throw PerceptionError("segmentation: the image is empty");
  if (image_bgr.type() != CV_8UC3) {
    throw PerceptionError("segmentation: expected an 8-bit 3-channel BGR image");
  }
  calibration.validate();
  const double floor_radius_px =
      calibration.radius_px - options.rim_exclusion_mm / calibration.mm_per_px;

  Segmentation out;
  out.floor_mask = cv::Mat::zeros(image_bgr.size(), CV_8U);
  out.material_mask = cv::Mat::zeros(image_bgr.size(), CV_8U);
  out.coverage = cv::Mat::zeros(image_bgr.size(), CV_32F);
  if (floor_radius_px > 1.0) {
    constexpr int kShift = 4;
    cv::circle(out.floor_mask,
               cv::Point(static_cast<int>(std::lround(calibration.centre_px.x * 16)),
                         static_cast<int>(std::lround(calibration.centre_px.y * 16))),
               static_cast<int>(std::lround(floor_radius_px * 16)), cv::Scalar(255), cv::FILLED,
               cv::LINE_8, kShift);
  }
  out.floor_pixels = cv::countNonZero(out.floor_mask);
  if (out.floor_pixels < 1000) {
    throw PerceptionError(fmt::format(
        "segmentation: only {} floor pixels inside the {}x{} image (container centre ({:.0f}, "
        "{:.0f}) px, radius {:.0f} px): the calibration does not fit this image",
        out.floor_pixels, image_bgr.cols, image_bgr.rows, calibration.centre_px.x,
        calibration.centre_px.y, calibration.radius_px));
  }
  const cv::Rect roi = cv::boundingRect(out.floor_mask);
  const cv::Mat raw = image_bgr(roi);
  const cv::Mat floor = out.floor_mask(roi);
  cv::Mat smooth;
  cv::GaussianBlur(raw, smooth, cv::Size(3, 3), 0.0);

  // Pixel noise, from raw minus smoothed green on the floor (robust: median absolute).
  std::vector<double> diffs;
  for (int r = 0; r < roi.height; r += kSampleStep) {
    const auto* f = floor.ptr<unsigned char>(r);
    const auto* a = raw.ptr<cv::Vec3b>(r);
    const auto* b = smooth.ptr<cv::Vec3b>(r);
    for (int c = 0; c < roi.width; c += kSampleStep) {
      if (f[c] != 0) diffs.push_back(std::abs(static_cast<double>(a[c][1]) - b[c][1]));
    }
  }
  // 0.87: raw minus a 3x3 Gaussian keeps about 0.87 of the white noise sigma.
  const double pixel_sigma = std::max(0.5, 1.4826 * median_of(diffs) / 0.87);
  const double smooth_sigma = kSmoothedNoiseFactor * pixel_sigma;

  // Floor chromaticity: the median of the darkest fifth of the floor if that agrees with the
  // configured floor colour (material never darkens the floor), else the configured one.
  const double floor_sum = options.floor_bgr[0] + options.floor_bgr[1] + options.floor_bgr[2];
  cv::Vec3d floor_chroma = options.floor_bgr / std::max(1.0, floor_sum);
  {
    std::vector<double> sums;
    for (int r = 0; r < roi.height; r += kSampleStep) {
      const auto* f = floor.ptr<unsigned char>(r);
      const auto* s = smooth.ptr<cv::Vec3b>(r);
      for (int c = 0; c < roi.width; c += kSampleStep) {
        if (f[c] != 0) sums.push_back(static_cast<double>(s[c][0]) + s[c][1] + s[c][2]);
      }
    }
    const double dark_limit = quantile_of(sums, 0.2);
    std::array<std::vector<double>, 3> channels;
    for (int r = 0; r < roi.height; r += kSampleStep) {
      const auto* f = floor.ptr<unsigned char>(r);
      const auto* s = smooth.ptr<cv::Vec3b>(r);
      for (int c = 0; c < roi.width; c += kSampleStep) {
        const double sum = static_cast<double>(s[c][0]) + s[c][1] + s[c][2];
        if (f[c] == 0 || sum > dark_limit || sum < 3.0) continue;
        for (size_t k = 0; k < 3; ++k) channels[k].push_back(s[c][static_cast<int>(k)] / sum);
      }
    }
    const cv::Vec3d measured{median_of(channels[0]), median_of(channels[1]),
                             median_of(channels[2])};
    if (!channels[0].empty() && cv::norm(measured - floor_chroma) < 0.05) floor_chroma = measured;
  }

  // Chromaticity cue.
  cv::Mat chroma_material = cv::Mat::zeros(roi.size(), CV_8U);
  const double chroma_noise_per_sum = options.noise_sigmas * 1.41 * smooth_sigma;
  for (int r = 0; r < roi.height; ++r) {
    const auto* f = floor.ptr<unsigned char>(r);
    const auto* s = smooth.ptr<cv::Vec3b>(r);
    auto* m = chroma_material.ptr<unsigned char>(r);
    for (int c = 0; c < roi.width; ++c) {
      if (f[c] == 0) continue;
      const double sum = static_cast<double>(s[c][0]) + s[c][1] + s[c][2];
      if (sum < 3.0) continue;
      const double d0 = s[c][0] / sum - floor_chroma[0];
      const double d1 = s[c][1] / sum - floor_chroma[1];
      const double d2 = s[c][2] / sum - floor_chroma[2];
      const double threshold = std::max(options.min_chroma_distance, chroma_noise_per_sum / sum);
      if (d0 * d0 + d1 * d1 + d2 * d2 > threshold * threshold) m[c] = 255;
    }
  }

  // Brightness cue: a floor-brightness surface fitted to the pixels that look like floor.
  std::vector<Sample> samples;
  for (int r = 0; r < roi.height; r += kSampleStep) {
    const auto* f = floor.ptr<unsigned char>(r);
    const auto* s = smooth.ptr<cv::Vec3b>(r);
    const auto* m = chroma_material.ptr<unsigned char>(r);
    for (int c = 0; c < roi.width; c += kSampleStep) {
      if (f[c] == 0 || m[c] != 0) continue;
      samples.push_back({static_cast<double>(c), static_cast<double>(r),
                         (static_cast<double>(s[c][0]) + s[c][1] + s[c][2]) / 3.0});
    }
  }
  Surface surface;
  surface.u0 = roi.width / 2.0;
  surface.v0 = roi.height / 2.0;
  surface.scale = std::max(1.0, std::max(roi.width, roi.height) / 2.0);
  bool have_surface = false;
  const double smooth_sigma_y = smooth_sigma / std::sqrt(3.0);
  if (samples.size() >= 200) {
    // Iterated least squares keeping the majority: residual ratios within 3 robust sigmas
    // (at least 6 %) of their median. Shadowed floor (darker) and grey material (brighter)
    // fall out, the lit floor with its gradient stays.
    std::vector<const Sample*> chosen;
    for (const auto& s : samples) chosen.push_back(&s);
    std::vector<double> residuals(samples.size());
    for (int iteration = 0; iteration < 6; ++iteration) {
      if (!fit_surface(chosen, surface)) break;
      have_surface = true;
      std::vector<double> chosen_residuals;
      for (size_t i = 0; i < samples.size(); ++i) {
        residuals[i] = samples[i].y / std::max(1.0, surface.at(samples[i].u, samples[i].v)) - 1.0;
      }
      for (const Sample* c : chosen)
        chosen_residuals.push_back(residuals[static_cast<size_t>(c - samples.data())]);
      const double centre = median_of(chosen_residuals);
      for (auto& r : chosen_residuals) r = std::abs(r - centre);
      const double band = std::max(0.06, 3.0 * 1.4826 * median_of(chosen_residuals));
      chosen.clear();
      for (size_t i = 0; i < samples.size(); ++i) {
        if (std::abs(residuals[i] - centre) <= band) chosen.push_back(&samples[i]);
      }
    }
  }

  cv::Mat material = chroma_material.clone();
  cv::Mat ratio = cv::Mat::zeros(roi.size(), CV_32F);
  if (have_surface) {
    for (int r = 0; r < roi.height; ++r) {
      const auto* f = floor.ptr<unsigned char>(r);
      const auto* s = smooth.ptr<cv::Vec3b>(r);
      auto* m = material.ptr<unsigned char>(r);
      auto* q = ratio.ptr<float>(r);
      for (int c = 0; c < roi.width; ++c) {
        if (f[c] == 0) continue;
        const double fit = std::max(1.0, surface.at(c, r));
        const double y = (static_cast<double>(s[c][0]) + s[c][1] + s[c][2]) / 3.0;
        q[c] = static_cast<float>(y / fit);
        const double threshold = std::max(options.min_brightness_ratio,
                                          1.0 + options.noise_sigmas * smooth_sigma_y / fit);
        if (y > threshold * fit) m[c] = 255;
      }
    }
  }

  // Clean up: drop specks, fill small holes, stay on the floor.
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::morphologyEx(material, material, cv::MORPH_OPEN, kernel);
  cv::morphologyEx(material, material, cv::MORPH_CLOSE, kernel);
  cv::bitwise_and(material, floor, material);
  const int min_area_px =
      std::max(1, static_cast<int>(options.min_blob_area_mm2 /
                                   (calibration.mm_per_px * calibration.mm_per_px)));
  drop_small_components(material, min_area_px);
  cv::Mat holes;
  cv::bitwise_xor(floor, material, holes);  // floor without material
  cv::Mat kept_holes = holes.clone();
  drop_small_components(kept_holes, min_area_px);
  cv::bitwise_xor(holes, kept_holes, holes);  // the small holes only
  cv::bitwise_or(material, holes, material);

  // No floor in view to fit (material everywhere, a thin layer under patches or streaks):
  // the brightness ratio is taken against the darkest part of the floor instead, the
  // thinnest layer there is. Patches then still look thicker than the layer around them.
  bool have_reference = have_surface;
  if (!have_surface) {
    std::vector<double> levels;
    for (int r = 0; r < roi.height; r += kSampleStep) {
      const auto* f = floor.ptr<unsigned char>(r);
      const auto* s = smooth.ptr<cv::Vec3b>(r);
      for (int c = 0; c < roi.width; c += kSampleStep) {
        if (f[c] != 0) levels.push_back((static_cast<double>(s[c][0]) + s[c][1] + s[c][2]) / 3.0);
      }
    }
    const double reference = quantile_of(levels, 0.05);
    if (reference >= 1.0) {
      have_reference = true;
      for (int r = 0; r < roi.height; ++r) {
        const auto* f = floor.ptr<unsigned char>(r);
        const auto* s = smooth.ptr<cv::Vec3b>(r);
        auto* q = ratio.ptr<float>(r);
        for (int c = 0; c < roi.width; ++c) {
          if (f[c] != 0)
            q[c] = static_cast<float>((static_cast<double>(s[c][0]) + s[c][1] + s[c][2]) / 3.0 /
                                      reference);
        }
      }
    }
  }

  // Coverage estimate for the intensity model: brightness ratio between floor (1) and the
  // material's 95th percentile; without any reference every material pixel counts as 1.
  cv::Mat coverage = cv::Mat::zeros(roi.size(), CV_32F);
  double full_ratio = 0.0;
  if (have_reference) {
    std::vector<double> ratios;
    for (int r = 0; r < roi.height; r += kSampleStep) {
      const auto* m = material.ptr<unsigned char>(r);
      const auto* q = ratio.ptr<float>(r);
      for (int c = 0; c < roi.width; c += kSampleStep) {
        if (m[c] != 0) ratios.push_back(q[c]);
      }
    }
    // Against the darkest part the thin layer is most of the material: the thick part
    // (the patches) may be only a few percent of it.
    full_ratio = quantile_of(ratios, have_surface ? 0.95 : 0.99);
  }
  for (int r = 0; r < roi.height; ++r) {
    const auto* m = material.ptr<unsigned char>(r);
    const auto* q = ratio.ptr<float>(r);
    auto* a = coverage.ptr<float>(r);
    for (int c = 0; c < roi.width; ++c) {
      if (m[c] == 0) continue;
      a[c] = full_ratio > 1.2
                 ? static_cast<float>(std::clamp(
                       (static_cast<double>(q[c]) - 1.0) / (full_ratio - 1.0), 0.02, 1.0))
                 : 1.0F;
    }
  }

  material.copyTo(out.material_mask(roi));
  coverage.copyTo(out.coverage(roi));
  out.material_pixels = cv::countNonZero(out.material_mask);

  // The ring left out at the rim is assumed covered like the band just inside it.
  const double ring_px = calibration.radius_px - floor_radius_px;
  out.full_floor_pixels = CV_PI * calibration.radius_px * calibration.radius_px;
  const double ring_pixels = std::max(0.0, out.full_floor_pixels - out.floor_pixels);
  cv::Mat inner = cv::Mat::zeros(image_bgr.size(), CV_8U);
  if (floor_radius_px - ring_px > 1.0) {
    cv::circle(inner,
               cv::Point(static_cast<int>(std::lround(calibration.centre_px.x * 16)),
                         static_cast<int>(std::lround(calibration.centre_px.y * 16))),
               static_cast<int>(std::lround((floor_radius_px - std::max(ring_px, 2.0)) * 16)),
               cv::Scalar(255), cv::FILLED, cv::LINE_8, 4);
  }
  cv::Mat band;
  cv::bitwise_and(out.floor_mask, ~inner, band);
  const int band_pixels = cv::countNonZero(band);
  cv::bitwise_and(band, out.material_mask, band);
  const double band_fraction =
      band_pixels > 0 ? static_cast<double>(cv::countNonZero(band)) / band_pixels : 0.0;
  out.estimated_covered_pixels = out.material_pixels + ring_pixels * band_fraction;
  return out;
}

}  // namespace granular::perception
