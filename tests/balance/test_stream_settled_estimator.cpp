// The host's settled-value estimate on a balance's stream: it finds the resting value of a
// damped pan from the first part of its response, detects a new load and restarts, and says
// nothing (not valid) while the stream does not fit a settling pan.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granular/balance/stream_settled_estimator.hpp"

namespace granular::balance {
namespace {

/// A pan at rest on `from_mg` whose load steps to `to_mg` at t = 0, as a balance shows it:
/// the second-order step response, white noise, rounded to the display step.
struct PanStream {
  double from_mg, to_mg, hz = 0.8, zeta = 0.8, noise_mg = 0.03, readability_mg = 0.1;
  std::mt19937_64 rng{3};
  double at(double t_s) {
    const double wn = 2 * std::numbers::pi * hz, s = zeta * wn,
                 wd = wn * std::sqrt(1 - zeta * zeta);
    double y = from_mg;
    if (t_s >= 0) {
      y = to_mg - (to_mg - from_mg) * std::exp(-s * t_s) *
                      (std::cos(wd * t_s) + s / wd * std::sin(wd * t_s));
    }
    y += std::normal_distribution<double>(0.0, noise_mg)(rng);
    return std::round(y / readability_mg) * readability_mg;
  }
};

TEST(StreamSettledEstimator, FindsTheRestingValueLongBeforeThePanSettles) {
  StreamSettledEstimator est({});  // 20 Hz, 0.8 Hz, zeta 0.8
  PanStream pan{15000.0, 15042.0};
  for (int k = -20; k < 0; ++k) est.add(pan.at(k / 20.0));
  ASSERT_TRUE(est.valid());
  EXPECT_NEAR(est.estimate_mg(), 15000.0, 0.1);
  const auto restarts_before = est.restarts();
  double valid_at_s = -1;
  for (int k = 0; k < 60 && valid_at_s < 0; ++k) {
    est.add(pan.at(k / 20.0));
    if (est.restarts() > restarts_before && est.valid()) valid_at_s = k / 20.0;
  }
  ASSERT_GT(valid_at_s, 0.0) << "no valid estimate within 3 s of the step";
  std::printf("valid %.2f s after a 42 mg step: %.3f mg (se %.3f)\n", valid_at_s, est.estimate_mg(),
              est.standard_error_mg());
  EXPECT_NEAR(est.estimate_mg(), 15042.0, 0.3);
  // The pan itself is still 2 % of the step away at about 1 s: the estimate is earlier.
  EXPECT_LT(valid_at_s, 1.0);
  // And it converges on the resting value.
  for (int k = 60; k < 100; ++k) est.add(pan.at(k / 20.0));
  EXPECT_TRUE(est.valid());
  EXPECT_NEAR(est.estimate_mg(), 15042.0, 0.06);
}

TEST(StreamSettledEstimator, AStreamThatKeepsChangingIsNeverValid) {
  StreamSettledEstimator est({});
  // Material poured at 20 mg/s: not a settling pan.
  for (int k = 0; k < 100; ++k) {
    est.add(15000.0 + 20.0 * k / 20.0 + 0.8 * std::sin(k * 1.3));
    if (k > 10) {
      EXPECT_FALSE(est.valid()) << "reading " << k;
    }
  }
}

TEST(StreamSettledEstimator, IgnoresNonFiniteReadingsAndRefusesBadSettings) {
  StreamSettledEstimator est({});
  for (int k = 0; k < 20; ++k) est.add(k == 5 ? std::nan("") : 100.0);
  EXPECT_TRUE(est.valid());
  EXPECT_NEAR(est.estimate_mg(), 100.0, 1e-9);
  StreamEstimatorSettings bad;
  bad.pan_damping = 1.2;
  EXPECT_THROW(StreamSettledEstimator{bad}, std::invalid_argument);
  bad = {};
  bad.update_rate_hz = 0;
  EXPECT_THROW(StreamSettledEstimator{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace granular::balance
