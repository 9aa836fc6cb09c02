// The world mismatches (hil/world/mismatch.hpp): the table, and for each mismatch that the
// world really departs from the nominal one the named way and by about the named amount.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/pan_identification.hpp"
#include "granular/common/errors.hpp"
#include "granular/world/mismatch.hpp"

namespace gw = granular::world;
using namespace std::chrono_literals;

namespace {

const std::vector<std::string> kNames{"coverage-curve", "floor-colour", "uneven-light",
                                      "glare",          "camera-gain",  "camera-lens",
                                      "pan-off",        "scale-drift",  "scoop-geometry"};

/// The built-in world, camera without pixel noise so that images compare exactly.
gw::WorldConfig nominal() {
  gw::WorldConfig c = gw::WorldConfig::defaults();
  c.camera.noise_sd = 0.0;
  return c;
}

gw::WorldConfig with(const std::string& name) {
  gw::WorldConfig c = nominal();
  gw::apply_mismatches(c, {name});
  return c;
}

gw::HeightField empty_field(const gw::WorldConfig& c) {
  return {c.source.inner_diameter_mm / 2.0, c.cell_mm, c.material.bulk_density_mg_per_mm3,
          c.material.repose_angle_deg};
}

/// A flat disk of material `h_mm` high, `radius_mm` around (x, y) (container frame, mm).
void add_plateau(gw::HeightField& f, double x_mm, double y_mm, double radius_mm, double h_mm) {
  for (int iy = 0; iy < f.cells_per_side(); ++iy)
    for (int ix = 0; ix < f.cells_per_side(); ++ix)
      if (f.inside(ix, iy) &&
          std::hypot(f.cell_x_mm(ix) - x_mm, f.cell_y_mm(iy) - y_mm) <= radius_mm)
        f.add(f.index(ix, iy), f.quanta_for_height(h_mm));
}

cv::Mat render(const gw::WorldConfig& c, const gw::HeightField& f) {
  return gw::render_height_field_bgr(f, c.material, c.camera, 7);
}

/// Pixel of a container point (camera convention: x right, y up).
cv::Point pixel(const gw::WorldConfig& c, double x_mm, double y_mm) {
  const double mm_per_px = c.source.inner_diameter_mm / 2.0 / c.camera.inner_radius_px;
  return {static_cast<int>(std::lround(c.camera.centre_u_px + x_mm / mm_per_px)),
          static_cast<int>(std::lround(c.camera.centre_v_px - y_mm / mm_per_px))};
}

double level_sum(const cv::Mat& img, cv::Point p) {
  const cv::Vec3b& b = img.at<cv::Vec3b>(p);
  return static_cast<double>(b[0]) + b[1] + b[2];
}

/// Mean over the pixels within radius_px of p of level_sum(a) - level_sum(b).
double mean_difference(const cv::Mat& a, const cv::Mat& b, cv::Point p, int radius_px) {
  double sum = 0.0;
  int n = 0;
  for (int dv = -radius_px; dv <= radius_px; ++dv)
    for (int du = -radius_px; du <= radius_px; ++du) {
      if (du * du + dv * dv > radius_px * radius_px) continue;
      const cv::Point q(p.x + du, p.y + dv);
      sum += level_sum(a, q) - level_sum(b, q);
      ++n;
    }
  return sum / n;
}

bool on_floor(const gw::WorldConfig& c, int u, int v, double margin_px) {
  return std::hypot(u - c.camera.centre_u_px, v - c.camera.centre_v_px) <=
         c.camera.inner_radius_px - margin_px;
}

}  // namespace

// ---- The table -----------------------------------------------------------------------------

TEST(MismatchTable, NamesTheEightMismatchesInOrderEachWithADescription) {
  std::vector<std::string> names;
  for (const gw::Mismatch& m : gw::mismatches()) {
    names.emplace_back(m.name);
    EXPECT_GT(m.description.size(), 30u) << m.name;
    EXPECT_LT(m.description.size(), 220u) << m.name;
    EXPECT_EQ(m.description.find('\n'), std::string_view::npos) << m.name;
    ASSERT_NE(m.apply, nullptr);
  }
  EXPECT_EQ(names, kNames);
}

TEST(MismatchTable, AllExpandsToEveryMismatchAndNamesCountOnce) {
  auto names_of = [](const std::vector<const gw::Mismatch*>& ms) {
    std::vector<std::string> out;
    for (const gw::Mismatch* m : ms) out.emplace_back(m->name);
    return out;
  };
  EXPECT_EQ(names_of(gw::resolve_mismatches({"all"})), kNames);
  EXPECT_EQ(names_of(gw::resolve_mismatches({"glare", "all", "pan-off"})), kNames);
  EXPECT_EQ(names_of(gw::resolve_mismatches({"pan-off", "glare", "pan-off"})),
            (std::vector<std::string>{"glare", "pan-off"}));
  EXPECT_TRUE(gw::resolve_mismatches({}).empty());

  // "all" changes what each of them changes, and the result is a valid world.
  gw::WorldConfig all = nominal();
  gw::apply_mismatches(all, {"all"});
  EXPECT_NO_THROW(all.validate());
  const gw::WorldConfig n = nominal();
  EXPECT_GT(all.camera.coverage_gamma_shape, 0.0);
  EXPECT_NE(all.camera.floor_bgr, n.camera.floor_bgr);
  EXPECT_GT(all.camera.vignetting_corner_loss, 0.0);
  EXPECT_GT(all.camera.lamp_height_px, 0.0);
  EXPECT_GT(all.camera.glare_peak_levels, 0.0);
  EXPECT_NE(all.camera.exposure_gain, 1.0);
  EXPECT_NE(all.scale.natural_frequency_hz, n.scale.natural_frequency_hz);
  EXPECT_NE(all.scale.drift_ramp_mg_per_min, 0.0);
  EXPECT_NE(all.scoop.floor_length_mm, n.scoop.floor_length_mm);
}

TEST(MismatchTable, AnUnknownNameIsRefusedNamingItAndTheValidNames) {
  gw::WorldConfig c = nominal();
  try {
    gw::apply_mismatches(c, {"glare", "pan-of"});
    FAIL() << "no error";
  } catch (const granular::UsageError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'pan-of'"), std::string::npos) << what;
    for (const std::string& name : kNames) EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find("all"), std::string::npos) << what;
  }
  EXPECT_THROW((void)gw::resolve_mismatches({""}), granular::UsageError);
  EXPECT_THROW((void)gw::resolve_mismatches({"Glare"}), granular::UsageError);
  // A refused list changes nothing.
  EXPECT_EQ(c.camera.glare_peak_levels, 0.0);
}

TEST(MismatchTable, EachMismatchIsAValidWorldAndNoneIsTheNominal) {
  for (const std::string& name : kNames) EXPECT_NO_THROW(with(name).validate()) << name;
  gw::WorldConfig c = gw::WorldConfig::defaults();
  gw::apply_mismatches(c, {});
  gw::HeightField f = empty_field(c);
  add_plateau(f, 5.0, 5.0, 10.0, 0.4);
  EXPECT_EQ(cv::norm(gw::render_height_field_bgr(f, c.material, c.camera, 3),
                     gw::render_height_field_bgr(f, gw::WorldConfig::defaults().material,
                                                 gw::WorldConfig::defaults().camera, 3),
                     cv::NORM_INF),
            0.0);
}

TEST(MismatchTable, TheWorldSettingsAreValidated) {
  auto refused = [](auto change) {
    gw::CameraConfig c;
    change(c);
    EXPECT_THROW(c.validate(), std::invalid_argument);
  };
  refused([](gw::CameraConfig& c) { c.floor_bgr[1] = 300.0; });
  refused([](gw::CameraConfig& c) { c.coverage_gamma_shape = -1.0; });
  refused([](gw::CameraConfig& c) { c.vignetting_corner_loss = 1.0; });
  refused([](gw::CameraConfig& c) { c.lamp_height_px = -5.0; });
  refused([](gw::CameraConfig& c) { c.glare_peak_levels = NAN; });
  refused([](gw::CameraConfig& c) { c.glare_radius_px = 0.0; });
  refused([](gw::CameraConfig& c) { c.exposure_gain = 0.0; });
  gw::ScaleConfig s;
  s.drift_ramp_mg_per_min = INFINITY;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

// ---- The camera ----------------------------------------------------------------------------

TEST(MismatchCamera, CoverageCurveMakesALayerLookThinnerThanTheExponentialLaw) {
  const gw::WorldConfig n = nominal(), m = with("coverage-curve");
  const double h0 = n.material.camera_h0_mm;
  gw::HeightField f = empty_field(n);
  add_plateau(f, -12.0, 0.0, 6.0, h0);
  add_plateau(f, 12.0, 0.0, 6.0, 3.0 * h0);
  const gw::HeightField bare = empty_field(n);
  const cv::Mat in = render(n, f), im = render(m, f), bn = render(n, bare), bm = render(m, bare);
  // The same floor, the same material colour: only the coverage differs.
  EXPECT_EQ(cv::norm(bn, bm, cv::NORM_INF), 0.0);
  for (const double h_over_h0 : {1.0, 3.0}) {
    const cv::Point p = pixel(n, h_over_h0 == 1.0 ? -12.0 : 12.0, 0.0);
    // Contrast against the bare floor is alpha * (material - floor): its ratio is the alphas'.
    const double ratio = mean_difference(im, bm, p, 12) / mean_difference(in, bn, p, 12);
    const double expected = (h_over_h0 / (1.0 + h_over_h0)) / (1.0 - std::exp(-h_over_h0));
    EXPECT_NEAR(ratio, expected, 0.02) << "h = " << h_over_h0 << " h0";
    EXPECT_LT(ratio, 0.81);
  }
}

TEST(MismatchCamera, FloorColourChangesTheFloorNotTheTableRimOrThickMaterial) {
  const gw::WorldConfig n = nominal(), m = with("floor-colour");
  gw::HeightField f = empty_field(n);
  add_plateau(f, 10.0, 0.0, 6.0, 5.0);  // thick: alpha ~ 1, the floor does not show
  const cv::Mat in = render(n, f), im = render(m, f);
  const cv::Vec3b floor_n = in.at<cv::Vec3b>(pixel(n, -10.0, 0.0));
  const cv::Vec3b floor_m = im.at<cv::Vec3b>(pixel(n, -10.0, 0.0));
  const std::array<double, 3> nominal_bgr{45.0, 40.0, 38.0}, true_bgr{66.0, 56.0, 48.0};
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(static_cast<double>(floor_m[k]) / floor_n[k],
                true_bgr[static_cast<std::size_t>(k)] / nominal_bgr[static_cast<std::size_t>(k)],
                0.04)
        << k;
  // Noticeably brighter (38 %) and of another chromaticity (0.035 away, less after rounding).
  const double sum_n = static_cast<double>(floor_n[0]) + floor_n[1] + floor_n[2];
  const double sum_m = static_cast<double>(floor_m[0]) + floor_m[1] + floor_m[2];
  EXPECT_NEAR(sum_m / sum_n, 170.0 / 123.0, 0.03);
  double chroma2 = 0.0;
  for (int k = 0; k < 3; ++k) chroma2 += std::pow(floor_m[k] / sum_m - floor_n[k] / sum_n, 2);
  EXPECT_GT(std::sqrt(chroma2), 0.025);
  // Table, rim and the thick material look as before.
  EXPECT_EQ(in.at<cv::Vec3b>(5, 5), im.at<cv::Vec3b>(5, 5));
  const cv::Point rim(static_cast<int>(n.camera.centre_u_px + n.camera.inner_radius_px + 5.0),
                      static_cast<int>(n.camera.centre_v_px));
  EXPECT_EQ(in.at<cv::Vec3b>(rim), im.at<cv::Vec3b>(rim));
  EXPECT_LT(std::abs(mean_difference(im, in, pixel(n, 10.0, 0.0), 10)), 1.0);
}

TEST(MismatchCamera, UnevenLightVariesTheFloorStronglyAndBeyondAQuadratic) {
  const gw::WorldConfig n = nominal(), m = with("uneven-light");
  const gw::HeightField f = empty_field(n);
  const cv::Mat in = render(n, f), im = render(m, f);
  // The floor's brightness across the disk (away from the rim), and a quadratic surface
  // fitted to it (what perception's brightness cue fits).
  auto spread_and_misfit = [&](const cv::Mat& img) {
    double lo = 1e9, hi = 0.0;
    cv::Mat ata = cv::Mat::zeros(6, 6, CV_64F), atb = cv::Mat::zeros(6, 1, CV_64F);
    std::vector<std::array<double, 3>> samples;
    for (int v = 0; v < img.rows; v += 4)
      for (int u = 0; u < img.cols; u += 4) {
        if (!on_floor(n, u, v, 8.0)) continue;
        const double y = level_sum(img, {u, v});
        lo = std::min(lo, y);
        hi = std::max(hi, y);
        const double x1 = (u - n.camera.centre_u_px) / n.camera.inner_radius_px;
        const double y1 = (v - n.camera.centre_v_px) / n.camera.inner_radius_px;
        const double row[6] = {1.0, x1, y1, x1 * x1, x1 * y1, y1 * y1};
        for (int i = 0; i < 6; ++i) {
          atb.at<double>(i) += row[i] * y;
          for (int j = 0; j < 6; ++j) ata.at<double>(i, j) += row[i] * row[j];
        }
        samples.push_back({x1, y1, y});
      }
    cv::Mat p;
    cv::solve(ata, atb, p, cv::DECOMP_CHOLESKY);
    double worst = 0.0;
    for (const auto& s : samples) {
      const double fit = p.at<double>(0) + p.at<double>(1) * s[0] + p.at<double>(2) * s[1] +
                         p.at<double>(3) * s[0] * s[0] + p.at<double>(4) * s[0] * s[1] +
                         p.at<double>(5) * s[1] * s[1];
      worst = std::max(worst, std::abs(s[2] / fit - 1.0));
    }
    return std::pair{hi / lo, worst};
  };
  const auto [spread_n, misfit_n] = spread_and_misfit(in);
  const auto [spread_m, misfit_m] = spread_and_misfit(im);
  std::printf(
      "floor brightness max/min %.2f (nominal %.2f), worst quadratic misfit %.1f %% (%.1f %%)\n",
      spread_m, spread_n, 100.0 * misfit_m, 100.0 * misfit_n);
  EXPECT_LT(spread_n, 1.2);
  EXPECT_GT(spread_m, 2.0);
  EXPECT_LT(misfit_n, 0.03);  // 8-bit rounding of a linear gradient
  EXPECT_GT(misfit_m, 0.05);
  // Lit by the lamp at the upper right, dimmed at the lower left.
  EXPECT_GT(level_sum(im, pixel(n, 20.0, 15.0)), 1.2 * level_sum(in, pixel(n, 20.0, 15.0)));
  EXPECT_LT(level_sum(im, pixel(n, -20.0, -15.0)), 0.75 * level_sum(in, pixel(n, -20.0, -15.0)));
}

TEST(MismatchCamera, GlareSaturatesABlobOnTheFloorAndNothingFarFromIt) {
  const gw::WorldConfig n = nominal(), m = with("glare");
  const gw::HeightField f = empty_field(n);
  const cv::Mat in = render(n, f), im = render(m, f);
  const double gu = m.camera.glare_u_px, gv = m.camera.glare_v_px, sd = m.camera.glare_radius_px;
  ASSERT_TRUE(on_floor(n, static_cast<int>(gu), static_cast<int>(gv), 3.0 * sd));
  int saturated_n = 0, saturated_m = 0, far_changed = 0;
  double far_radius = 0.0;
  for (int v = 0; v < im.rows; ++v)
    for (int u = 0; u < im.cols; ++u) {
      const bool white_n = in.at<cv::Vec3b>(v, u) == cv::Vec3b(255, 255, 255);
      const bool white_m = im.at<cv::Vec3b>(v, u) == cv::Vec3b(255, 255, 255);
      saturated_n += white_n ? 1 : 0;
      saturated_m += white_m ? 1 : 0;
      const double d = std::hypot(u - gu, v - gv);
      if (white_m) far_radius = std::max(far_radius, d);
      if (d > 8.0 * sd && in.at<cv::Vec3b>(v, u) != im.at<cv::Vec3b>(v, u)) ++far_changed;
    }
  std::printf("saturated pixels %d (nominal %d), out to %.1f px from the glare's centre\n",
              saturated_m, saturated_n, far_radius);
  EXPECT_EQ(saturated_n, 0);
  // A saturated disk of about 1.2 SD radius (floor at ~45 levels, +450 at the centre).
  const double r = 1.2 * sd;
  EXPECT_GT(saturated_m, 0.7 * std::numbers::pi * r * r);
  EXPECT_LT(saturated_m, 1.4 * std::numbers::pi * r * r);
  EXPECT_LT(far_radius, 1.5 * sd);
  EXPECT_EQ(far_changed, 0);
}

TEST(MismatchCamera, CameraGainBrightensEveryPixelBy18PercentSaturatingAt255) {
  const gw::WorldConfig n = nominal(), m = with("camera-gain");
  gw::HeightField f = empty_field(n);
  add_plateau(f, 0.0, 0.0, 12.0, 2.0);
  const cv::Mat in = render(n, f), im = render(m, f);
  int saturated = 0, checked = 0;
  double ratio_sum = 0.0;
  for (int v = 0; v < in.rows; ++v)
    for (int u = 0; u < in.cols; ++u)
      for (int k = 0; k < 3; ++k) {
        const double a = in.at<cv::Vec3b>(v, u)[k], b = im.at<cv::Vec3b>(v, u)[k];
        if (1.18 * a > 256.0) {
          ASSERT_EQ(b, 255.0) << u << "," << v;
          ++saturated;
        } else if (1.18 * a < 254.0) {
          ASSERT_NEAR(b, 1.18 * a, 1.1) << u << "," << v;
          if (a >= 20.0) {
            ratio_sum += b / a;
            ++checked;
          }
        }
      }
  EXPECT_GT(saturated, 100);  // the rim's glare
  EXPECT_NEAR(ratio_sum / checked, 1.18, 0.01);
}

// ---- The scale -----------------------------------------------------------------------------

namespace {

gw::ScaleConfig quiet(gw::ScaleConfig s) {
  s.noise_sd_mg = 0.0;
  s.drift_sd_mg = 0.0;
  return s;
}

}  // namespace

TEST(MismatchScale, PanOffRespondsTenPercentSlowerThanNominal) {
  const gw::ScaleConfig sn = quiet(nominal().scale), sm = quiet(with("pan-off").scale);
  const auto idn = granular::testing::identify_pan(gw::ScaleModel(sn, 1, 12000.0));
  const auto idm = granular::testing::identify_pan(gw::ScaleModel(sm, 1, 12000.0));
  std::printf("identified pan: %.4f Hz, zeta %.4f (nominal %.4f Hz, zeta %.4f)\n",
              idm.natural_frequency_hz, idm.damping_ratio, idn.natural_frequency_hz,
              idn.damping_ratio);
  // The identification recovers the nominal pan ...
  EXPECT_NEAR(idn.natural_frequency_hz, 0.8, 0.01);
  EXPECT_NEAR(idn.damping_ratio, 0.8, 0.01);
  // ... and finds the mismatched one 10 % off in both.
  EXPECT_NEAR(idm.natural_frequency_hz / idn.natural_frequency_hz, 0.9, 0.01);
  EXPECT_NEAR(idm.damping_ratio / idn.damping_ratio, 0.9, 0.01);
  // Everything else about the balance is the nominal one.
  EXPECT_EQ(sm.gain_counts_per_mg, sn.gain_counts_per_mg);
  EXPECT_EQ(sm.offset_counts, sn.offset_counts);
}

TEST(MismatchScale, ScaleDriftRampsAboutOneMgPerMinuteOverMinutes) {
  const gw::ScaleConfig sn = nominal().scale, sm = with("scale-drift").scale;
  std::vector<double> wander;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    gw::ScaleModel nominal_pan(sn, seed, 12500.0), drifting_pan(sm, seed, 12500.0);
    double nominal_worst = 0.0;
    for (auto t = 10s; t <= 300s; t += 10s) {
      nominal_pan.advance_to(t);
      drifting_pan.advance_to(t);
      nominal_worst = std::max(nominal_worst, std::abs(nominal_pan.drift_mg()));
    }
    // Nominal: a few hundredths of a mg; mismatched: 5 mg after 5 minutes, give or take.
    EXPECT_LT(nominal_worst, 0.35) << seed;
    EXPECT_GT(drifting_pan.drift_mg(), 3.0) << seed;
    EXPECT_LT(drifting_pan.drift_mg(), 7.0) << seed;
    wander.push_back(drifting_pan.drift_mg() - 5.0);
    // The balance reads it: counts = offset + gain * (load + drift + noise).
    const double read_mg =
        (drifting_pan.sample_counts(300s) - sm.offset_counts) / sm.gain_counts_per_mg -
        drifting_pan.displacement_mg();
    EXPECT_NEAR(read_mg, drifting_pan.drift_mg(), 0.2) << seed;
  }
  // The OU wander around the ramp: about 0.3 mg SD (nominal 0.05 mg).
  double sum2 = 0.0;
  for (const double w : wander) sum2 += w * w;
  const double sd = std::sqrt(sum2 / static_cast<double>(wander.size()));
  EXPECT_GT(sd, 0.15);
  EXPECT_LT(sd, 0.55);
}

// ---- The scoop -----------------------------------------------------------------------------

TEST(MismatchScoop, TheTrueScoopIsFivePercentLargerInEveryDimension) {
  const gw::WorldConfig n = nominal(), m = with("scoop-geometry");
  EXPECT_DOUBLE_EQ(m.scoop.floor_length_mm, 1.05 * n.scoop.floor_length_mm);
  EXPECT_DOUBLE_EQ(m.scoop.floor_width_mm, 1.05 * n.scoop.floor_width_mm);
  EXPECT_DOUBLE_EQ(m.scoop.wall_height_mm, 1.05 * n.scoop.wall_height_mm);
  EXPECT_NEAR(m.scoop.capacity_mm3 / n.scoop.capacity_mm3, 1.157625, 1e-9);
  // The world holds that much more in it.
  const gw::World wn(n, 1), wm(m, 1);
  EXPECT_NEAR(wm.scoop_contents().capacity_mg() / wn.scoop_contents().capacity_mg(), 1.157625,
              1e-9);
}

TEST(MismatchCamera, CameraLensShowsAPatchWhereTheTurnedDistortedCameraSeesIt) {
  const gw::WorldConfig n = nominal(), m = with("camera-lens");
  EXPECT_FALSE(n.camera.has_lens_model());
  ASSERT_TRUE(m.camera.has_lens_model());
  EXPECT_EQ(m.camera.rotation_deg, 6.0);
  gw::HeightField f = empty_field(n);
  const double x_mm = 18.0, y_mm = 8.0;
  add_plateau(f, x_mm, y_mm, 4.0, 2.0);
  const cv::Mat img = render(m, f);
  // The patch's centroid (bright pixels) against the camera's own projection of its centre:
  // turned by -6 deg into image axes, 2 % fewer pixels per mm, then distorted.
  double su = 0, sv = 0, count = 0;
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u)
      if (std::hypot(u - 320.0, v - 240.0) < 170.0 && level_sum(img, {u, v}) > 300.0) {
        su += u;
        sv += v;
        ++count;
      }
  ASSERT_GT(count, 100.0);
  const double radius_mm = m.source.inner_diameter_mm / 2.0;
  const double px_per_mm = m.camera.inner_radius_px / radius_mm;
  const double a = -6.0 * std::numbers::pi / 180.0;
  const cv::Point2d ideal{
      m.camera.centre_u_px + px_per_mm * (std::cos(a) * x_mm - std::sin(a) * y_mm),
      m.camera.centre_v_px - px_per_mm * (std::sin(a) * x_mm + std::cos(a) * y_mm)};
  const cv::Point2d raw = m.camera.distort_px(ideal);
  std::printf("patch centroid (%.2f, %.2f) px, projected (%.2f, %.2f), nominal (%d, %d)\n",
              su / count, sv / count, raw.x, raw.y, pixel(n, x_mm, y_mm).x, pixel(n, x_mm, y_mm).y);
  EXPECT_NEAR(su / count, raw.x, 1.0);
  EXPECT_NEAR(sv / count, raw.y, 1.0);
  // And the camera's own map agrees: undistort inverts distort, raw_px_to_mm finds the point.
  const cv::Point2d back = m.camera.undistort_px(raw);
  EXPECT_NEAR(back.x, ideal.x, 1e-4);
  EXPECT_NEAR(back.y, ideal.y, 1e-4);
  const cv::Point2d p = m.camera.raw_px_to_mm(raw, radius_mm);
  EXPECT_NEAR(p.x, x_mm, 1e-4);
  EXPECT_NEAR(p.y, y_mm, 1e-4);
  // The nominal camera is unchanged by the new geometry: its map is the old one.
  const cv::Point2d q = n.camera.raw_px_to_mm({400.0, 200.0}, radius_mm);
  EXPECT_NEAR(q.x, 80.0 * radius_mm / n.camera.inner_radius_px, 1e-9);
  EXPECT_NEAR(q.y, 40.0 * radius_mm / n.camera.inner_radius_px, 1e-9);
}
