#include "granular/world/mismatch.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>

#include "granular/common/errors.hpp"

namespace granular::world {
namespace {

// The values, each explained in docs/reference/world-model.md ("Model mismatches").

// coverage-curve: a patchy layer (thickness Gamma distributed with shape 1 about its mean):
// alpha = 1 - 1 / (1 + h / h0) = h / (h + h0).
constexpr double kCoverageGammaShape = 1.0;

// floor-colour: a lighter, bluer grey floor than the nominal (45, 40, 38).
constexpr std::array<double, 3> kFloorBgr{66.0, 56.0, 48.0};

// uneven-light: cos^4 vignetting losing 40 % at the image corners, and a point lamp 3
// container radii above the image plane, 1.5 radii right of and 1.125 radii above the
// container centre.
constexpr double kVignettingCornerLoss = 0.4;
constexpr double kLampRightRadii = 1.5, kLampUpRadii = 1.125, kLampHeightRadii = 3.0;

// glare: a white highlight of 450 levels at its centre (on the bare floor saturated out to
// 1.2 standard deviations, about 8 mm across), Gaussian with a standard deviation of 0.1 container
// radii, 0.35 radii left of and 0.3 radii below the container centre.
constexpr double kGlarePeakLevels = 450.0;
constexpr double kGlareRadiusRadii = 0.1;
constexpr double kGlareLeftRadii = 0.35, kGlareDownRadii = 0.3;

// camera-gain: 18 % more gain (exposure).
constexpr double kExposureGain = 1.18;

// pan-off: the pan's natural frequency and damping ratio both 10 % lower than commissioned
// (a moving mass 23 % larger: wn ~ 1/sqrt(m), zeta ~ 1/sqrt(m)).
constexpr double kPanFactor = 0.9;

// scale-drift: a ramp of 1 mg per minute and an OU wander of 0.3 mg SD with a 60 s
// correlation time (nominal 0.05 mg, 120 s).
constexpr double kDriftRampMgPerMin = 1.0;
constexpr double kDriftSdMg = 0.3;
constexpr double kDriftTimeConstantS = 60.0;

// scoop-geometry: every dimension of the true scoop 5 % larger than the cell file's.
constexpr double kScoopScale = 1.05;

// camera-lens: the camera turned 6 deg about its axis, 2 % farther from the container
// (2 % more mm per pixel) and a barrel lens (k1 = -0.2, k2 = 0.05 at a 640 px focal length:
// -1.8 % at the container's rim, -7 % at the image corners).
constexpr double kLensRotationDeg = 6.0;
constexpr double kLensScale = 1.02;
constexpr double kLensK1 = -0.2, kLensK2 = 0.05, kLensFocalPx = 640.0;

void camera_lens(WorldConfig& c) {
  c.camera.rotation_deg = kLensRotationDeg;
  c.camera.inner_radius_px /= kLensScale;
  c.camera.focal_px = kLensFocalPx;
  c.camera.distortion = {kLensK1, kLensK2, 0.0, 0.0, 0.0};
}

void coverage_curve(WorldConfig& c) {
  c.camera.coverage_gamma_shape = kCoverageGammaShape;
}

void floor_colour(WorldConfig& c) {
  c.camera.floor_bgr = kFloorBgr;
}

void uneven_light(WorldConfig& c) {
  const double r = c.camera.inner_radius_px;
  c.camera.vignetting_corner_loss = kVignettingCornerLoss;
  c.camera.lamp_u_px = c.camera.centre_u_px + kLampRightRadii * r;
  c.camera.lamp_v_px = c.camera.centre_v_px - kLampUpRadii * r;
  c.camera.lamp_height_px = kLampHeightRadii * r;
}

void glare(WorldConfig& c) {
  const double r = c.camera.inner_radius_px;
  c.camera.glare_peak_levels = kGlarePeakLevels;
  c.camera.glare_radius_px = kGlareRadiusRadii * r;
  c.camera.glare_u_px = c.camera.centre_u_px - kGlareLeftRadii * r;
  c.camera.glare_v_px = c.camera.centre_v_px + kGlareDownRadii * r;
}

void camera_gain(WorldConfig& c) {
  c.camera.exposure_gain = kExposureGain;
}

void pan_off(WorldConfig& c) {
  c.scale.natural_frequency_hz *= kPanFactor;
  c.scale.damping_ratio *= kPanFactor;
}

void scale_drift(WorldConfig& c) {
  c.scale.drift_ramp_mg_per_min = kDriftRampMgPerMin;
  c.scale.drift_sd_mg = kDriftSdMg;
  c.scale.drift_time_constant_s = kDriftTimeConstantS;
}

void scoop_geometry(WorldConfig& c) {
  c.scoop.floor_length_mm *= kScoopScale;
  c.scoop.floor_width_mm *= kScoopScale;
  c.scoop.wall_height_mm *= kScoopScale;
  c.scoop.capacity_mm3 *= kScoopScale * kScoopScale * kScoopScale;
}

constexpr std::array<Mismatch, 9> kMismatches{{
    {"coverage-curve",
     "the camera's coverage law is alpha = h / (h + h0) (a patchy layer) instead of the "
     "1 - exp(-h / h0) perception inverts: the same at h = 0, 0.50 instead of 0.63 at h0, 0.75 "
     "instead of 0.95 at 3 h0",
     coverage_curve},
    {"floor-colour",
     "the container floor is BGR (66, 56, 48) instead of the configured (45, 40, 38): 38 % "
     "brighter and bluer (chromaticity 0.035 away)",
     floor_colour},
    {"uneven-light",
     "cos^4 vignetting (-40 % at the image corners) and an off-centre point lamp on top of the "
     "nominal 12 % gradient: the floor's brightness varies 2.3x instead of 1.1x",
     uneven_light},
    {"glare",
     "a white specular highlight on the floor left of and below the centre: +450 levels at "
     "its centre (Gaussian, SD 0.1 container radius), saturated 255 over about 8 mm",
     glare},
    {"camera-gain",
     "the camera's gain is 18 % higher: every pixel 1.18x brighter, saturating at 255",
     camera_gain},
    {"camera-lens",
     "the camera is turned 6 deg about its axis, 2 % farther away and has a barrel lens "
     "(k1 -0.2, k2 0.05 at 640 px): the rim 1.8 % in; the host knows it only by `granular "
     "camera calibrate`",
     camera_lens},
    {"pan-off",
     "the scale pan's natural frequency and damping ratio are 10 % below what the board was "
     "commissioned with (0.72 Hz, 0.72 instead of 0.8 Hz, 0.8)",
     pan_off},
    {"scale-drift",
     "the balance drifts 1 mg per minute plus an OU wander of 0.3 mg SD over 60 s (nominal: no "
     "ramp, 0.05 mg over 120 s)",
     scale_drift},
    {"scoop-geometry",
     "the true scoop's floor length, width and wall height are 5 % larger than the cell file "
     "says (capacity 15.8 % larger); motion keeps the cell file's",
     scoop_geometry},
}};

}  // namespace

std::span<const Mismatch> mismatches() {
  return kMismatches;
}

std::vector<const Mismatch*> resolve_mismatches(const std::vector<std::string>& names) {
  std::vector<bool> chosen(kMismatches.size(), false);
  for (const std::string& name : names) {
    if (name == kAllMismatches) {
      std::fill(chosen.begin(), chosen.end(), true);
      continue;
    }
    const auto it = std::find_if(kMismatches.begin(), kMismatches.end(),
                                 [&name](const Mismatch& m) { return m.name == name; });
    if (it == kMismatches.end()) {
      std::string valid;
      for (const Mismatch& m : kMismatches) valid += std::string(m.name) + ", ";
      valid += kAllMismatches;
      throw UsageError(fmt::format("unknown world mismatch '{}' (valid: {})", name, valid));
    }
    chosen[static_cast<std::size_t>(it - kMismatches.begin())] = true;
  }
  std::vector<const Mismatch*> out;
  for (std::size_t i = 0; i < kMismatches.size(); ++i)
    if (chosen[i]) out.push_back(&kMismatches[i]);
  return out;
}

void apply_mismatches(WorldConfig& config, const std::vector<std::string>& names) {
  for (const Mismatch* m : resolve_mismatches(names)) m->apply(config);
}

}  // namespace granular::world
