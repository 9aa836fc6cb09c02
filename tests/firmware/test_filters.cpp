// Spike filter, low-pass and calibration against independently computed references.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/calibration.hpp"
#include "granular/firmware/low_pass_filter.hpp"
#include "granular/firmware/spike_filter.hpp"

using granular::firmware::ButterworthLowPass;
using granular::firmware::Calibration;
using granular::firmware::HampelFilter;

namespace {

// Reference Hampel decision computed by sorting copies in double precision.
std::int32_t reference_hampel(const std::int32_t* window, int n, std::int32_t newest, double k,
                              double floor_counts) {
  double sorted[16];
  for (int i = 0; i < n; ++i) sorted[i] = window[i];
  std::sort(sorted, sorted + n);
  const double median = sorted[n / 2];
  double dev[16];
  for (int i = 0; i < n; ++i) dev[i] = std::fabs(window[i] - median);
  std::sort(dev, dev + n);
  const double limit = std::max(k * 1.4826 * dev[n / 2], floor_counts);
  return std::fabs(newest - median) > limit ? static_cast<std::int32_t>(median) : newest;
}

std::uint32_t lcg(std::uint32_t& s) {
  s = s * 1664525U + 1013904223U;
  return s >> 8;
}

}  // namespace

FW_TEST(HampelFilter, MatchesSortedReferenceOnNoiseWithSpikes) {
  HampelFilter filter(3.0F, 5);
  std::int32_t history[HampelFilter::kWindow] = {};
  std::uint32_t seed = 42;
  int mismatches = 0;
  for (int i = 0; i < 3000; ++i) {
    std::int32_t x = 1000 + static_cast<std::int32_t>(lcg(seed) % 21U) - 10;
    if (i % 97 == 50) x += 5000;  // a glitch
    for (int j = 0; j + 1 < HampelFilter::kWindow; ++j) history[j] = history[j + 1];
    history[HampelFilter::kWindow - 1] = x;
    const std::int32_t y = filter.filter(x);
    if (i >= HampelFilter::kWindow - 1) {
      if (y != reference_hampel(history, HampelFilter::kWindow, x, 3.0, 5.0)) ++mismatches;
    }
  }
  FW_EXPECT_EQ(mismatches, 0);
}

FW_TEST(HampelFilter, RemovesSingleGlitchAndPassesRamp) {
  HampelFilter filter(3.0F, 2);
  for (int i = 0; i < 20; ++i) FW_EXPECT_EQ(filter.filter(100 + 3 * i), 100 + 3 * i);
  const std::int32_t out = filter.filter(100000);
  FW_EXPECT_TRUE(filter.last_rejected());
  FW_EXPECT_LT(out, 200);
  FW_EXPECT_EQ(filter.filter(100 + 3 * 21), 100 + 3 * 21);
}

FW_TEST(HampelFilter, HoldsIdealStepForHalfWindow) {
  HampelFilter filter(3.0F, 2);
  for (int i = 0; i < 10; ++i) filter.filter(0);
  int held = 0;
  for (int i = 0; i < 10; ++i) {
    if (filter.filter(5000) != 5000) ++held;
  }
  FW_EXPECT_EQ(held, (HampelFilter::kWindow - 1) / 2);
}

FW_TEST(ButterworthLowPass, MatchesCookbookDesignInDoublePrecision) {
  // Independent reference: the audio-EQ-cookbook low-pass (Q = 1/sqrt(2)) is the same
  // bilinear Butterworth design, derived through sin/cos instead of tan.
  const double fc = 10.0, fs = 1000.0;
  const double w0 = 2.0 * std::numbers::pi * fc / fs;
  const double alpha = std::sin(w0) / (2.0 / std::sqrt(2.0));
  const double a0 = 1.0 + alpha;
  const double b0 = (1.0 - std::cos(w0)) / 2.0 / a0, b1 = (1.0 - std::cos(w0)) / a0, b2 = b0;
  const double a1 = -2.0 * std::cos(w0) / a0, a2 = (1.0 - alpha) / a0;
  ButterworthLowPass filter;
  FW_ASSERT_TRUE(filter.configure(10.0F, 1000.0F));
  FW_EXPECT_NEAR(filter.b0(), b0, 1e-6);
  FW_EXPECT_NEAR(filter.a1(), a1, 1e-5);
  FW_EXPECT_NEAR(filter.a2(), a2, 1e-5);
  // Run both on a noisy step from 0 (reference started at rest at the first sample's value).
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  std::uint32_t seed = 7;
  double worst = 0.0;
  filter.filter(0.0F);
  for (int i = 0; i < 2000; ++i) {
    const double x =
        (i < 100 ? 0.0 : 50.0) + (static_cast<double>(lcg(seed) % 1000U) - 500.0) * 1e-4;
    const double y = b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    const float out = filter.filter(static_cast<float>(x));
    worst = std::max(worst, std::fabs(static_cast<double>(out) - y));
  }
  // Float coefficients move the poles by ~1e-7: the transient differs by ~1e-5 of the step.
  FW_EXPECT_LT(worst, 5e-4);
}

FW_TEST(ButterworthLowPass, CornerIsMinus3dBAndDcGainIsOne) {
  ButterworthLowPass filter;
  FW_ASSERT_TRUE(filter.configure(10.0F, 1000.0F));
  double peak = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const double x = std::sin(2.0 * std::numbers::pi * 10.0 * i / 1000.0);
    const double y = filter.filter(static_cast<float>(x));
    if (i > 2000) peak = std::max(peak, std::fabs(y));
  }
  FW_EXPECT_NEAR(20.0 * std::log10(peak), -3.01, 0.05);
  filter.reset();
  float y = 0.0F;
  for (int i = 0; i < 1000; ++i) y = filter.filter(123.0F);
  FW_EXPECT_NEAR(y, 123.0, 1e-3);
}

FW_TEST(ButterworthLowPass, RampLagEqualsDocumentedGroupDelay) {
  ButterworthLowPass filter;
  FW_ASSERT_TRUE(filter.configure(10.0F, 1000.0F));
  const double slope_per_sample = 0.01;  // 10 mg/s
  double lag_samples = 0.0;
  for (int i = 0; i < 3000; ++i) {
    const double x = slope_per_sample * i;
    const double y = filter.filter(static_cast<float>(x));
    lag_samples = (x - y) / slope_per_sample;
  }
  // Group delay at DC of the analogue prototype: sqrt(2) / (2 pi f_c) = 22.5 ms.
  FW_EXPECT_NEAR(lag_samples * 1e-3, std::sqrt(2.0) / (2.0 * std::numbers::pi * 10.0), 2e-4);
  FW_EXPECT_NEAR(filter.group_delay_s(), 0.0225079, 1e-5);
}

FW_TEST(ButterworthLowPass, RefusesBadDesignsAndNonFiniteSamples) {
  ButterworthLowPass filter;
  FW_EXPECT_FALSE(filter.configure(0.0F, 1000.0F));
  FW_EXPECT_FALSE(filter.configure(500.0F, 1000.0F));
  FW_EXPECT_FALSE(filter.configure(NAN, 1000.0F));
  FW_ASSERT_TRUE(filter.configure(10.0F, 1000.0F));
  filter.filter(5.0F);
  const float y = filter.filter(NAN);
  FW_EXPECT_NEAR(y, 5.0, 1e-6);
  FW_EXPECT_NEAR(filter.filter(5.0F), 5.0, 1e-5);
}

FW_TEST(Calibration, ConvertsCountsAndValidatesGain) {
  Calibration c;
  c.offset_counts = 1000;
  c.gain_mg_per_count = 0.02F;
  FW_EXPECT_NEAR(c.gross_mg(6000.0F), 100.0, 1e-4);
  FW_EXPECT_TRUE(c.valid());
  c.gain_mg_per_count = 0.0F;
  FW_EXPECT_FALSE(c.valid());
  c.gain_mg_per_count = INFINITY;
  FW_EXPECT_FALSE(c.valid());
}
