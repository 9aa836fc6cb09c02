// Stability detection on steps, ramps, impulses and noise (through the low-pass, as in the
// pipeline), and the whole scale pipeline's calibration steps.
#include <cmath>
#include <cstdint>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/low_pass_filter.hpp"
#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/stability_detector.hpp"

using namespace granular::firmware;

namespace {

// Gaussian noise from a seeded generator (Box-Muller), independent of the code under test.
struct Noise {
  std::uint64_t s;
  double next() {
    auto u = [this] {
      s = s * 6364136223846793005ULL + 1442695040888963407ULL;
      return (static_cast<double>(s >> 11) + 0.5) / 9007199254740992.0;
    };
    const double a = u(), b = u();
    return std::sqrt(-2.0 * std::log(a)) * std::cos(6.283185307179586 * b);
  }
};

struct Chain {
  ButterworthLowPass low_pass;
  StabilityDetector detector;
  Chain() {
    low_pass.configure(10.0F, 1000.0F);
    detector.configure(StabilityConfig{});
  }
  bool feed(double mg) {
    detector.update(low_pass.filter(static_cast<float>(mg)));
    return detector.stable();
  }
};

}  // namespace

FW_TEST(StabilityDetector, ConstantWithNoiseBecomesStableAfterOneWindow) {
  Chain chain;
  Noise noise{3};
  int first_stable_ms = -1;
  for (int i = 0; i < 2000; ++i) {
    if (chain.feed(500.0 + 0.03 * noise.next()) && first_stable_ms < 0) first_stable_ms = i;
  }
  FW_EXPECT_GE(first_stable_ms, 190);  // needs a full 200 ms window
  FW_EXPECT_LE(first_stable_ms, 260);
  FW_EXPECT_TRUE(chain.detector.stable());
}

FW_TEST(StabilityDetector, StepIsUnstableUntilFilterAndWindowHaveSettled) {
  Chain chain;
  for (int i = 0; i < 1000; ++i) chain.feed(0.0);
  FW_ASSERT_TRUE(chain.detector.stable());
  // Unstable within two decimated evaluations (20 ms), and stays so while the filter moves.
  bool stable_soon_after = false;
  for (int i = 0; i < 100; ++i) {
    const bool s = chain.feed(20.0);
    if (i >= 20) stable_soon_after = stable_soon_after || s;
  }
  FW_EXPECT_FALSE(stable_soon_after);
  int stable_at = -1;
  for (int i = 100; i < 2000; ++i) {
    if (chain.feed(20.0) && stable_at < 0) stable_at = i;
  }
  // The 10 Hz filter settles to 0.02 mg of 20 mg within about 0.1 s; then one window.
  FW_EXPECT_GT(stable_at, 200);
  FW_EXPECT_LT(stable_at, 450);
}

FW_TEST(StabilityDetector, SlowRampIsNeverStableAndSlopeIsMeasured) {
  Chain chain;
  bool ever = false;
  for (int i = 0; i < 3000; ++i) ever = chain.feed(100.0 + 1.0 * i * 1e-3) || ever;  // 1 mg/s
  FW_EXPECT_FALSE(ever);
  FW_EXPECT_NEAR(chain.detector.slope_mg_per_s(), 1.0, 0.02);
}

FW_TEST(StabilityDetector, RampBelowSlopeThresholdIsStable) {
  Chain chain;
  for (int i = 0; i < 3000; ++i) chain.feed(100.0 + 0.05 * i * 1e-3);  // 0.05 mg/s
  FW_EXPECT_TRUE(chain.detector.stable());
  FW_EXPECT_NEAR(chain.detector.slope_mg_per_s(), 0.05, 0.005);
}

FW_TEST(StabilityDetector, ImpulseBreaksStabilityForAboutOneWindow) {
  Chain chain;
  for (int i = 0; i < 1000; ++i) chain.feed(10.0);
  FW_ASSERT_TRUE(chain.detector.stable());
  chain.feed(60.0);  // a 5 ms disturbance of 50 mg (a grain hitting the pan)
  for (int i = 0; i < 4; ++i) chain.feed(60.0);
  int unstable_ms = 0;
  for (int i = 0; i < 1000; ++i) {
    if (!chain.feed(10.0)) ++unstable_ms;
  }
  FW_EXPECT_GT(unstable_ms, 150);
  FW_EXPECT_LT(unstable_ms, 450);
  FW_EXPECT_TRUE(chain.detector.stable());
}

FW_TEST(StabilityDetector, NoiseAboveThresholdIsNeverStableAndStddevIsMeasured) {
  StabilityDetector detector;
  FW_ASSERT_TRUE(detector.configure(StabilityConfig{200, 0.02F, 0.5F}));
  Noise noise{11};
  bool ever = false;
  double stddev_sum = 0.0;
  int evaluations = 0;
  for (int i = 0; i < 5000; ++i) {
    detector.update(static_cast<float>(5.0 + 0.1 * noise.next()));  // unfiltered 0.1 mg noise
    ever = ever || detector.stable();
    if (i > 300 && i % 10 == 9) {
      stddev_sum += static_cast<double>(detector.stddev_mg());
      ++evaluations;
    }
  }
  FW_EXPECT_FALSE(ever);
  FW_EXPECT_NEAR(stddev_sum / evaluations, 0.1, 0.01);
}

FW_TEST(StabilityDetector, ThresholdsAreConfigurableAndValidated) {
  StabilityDetector detector;
  FW_EXPECT_FALSE(detector.configure(StabilityConfig{10, 0.02F, 0.2F}));
  FW_EXPECT_FALSE(detector.configure(StabilityConfig{200, -1.0F, 0.2F}));
  FW_EXPECT_FALSE(detector.configure(StabilityConfig{200, 0.02F, NAN}));
  FW_EXPECT_FALSE(detector.configure(StabilityConfig{2000, 0.02F, 0.2F}));
  // A looser threshold accepts the 0.1 mg noise that the default refuses.
  FW_ASSERT_TRUE(detector.configure(StabilityConfig{500, 0.3F, 1.0F, 2.0F, 0}));
  FW_EXPECT_EQ(detector.config().window_ms, 500);
  Noise noise{5};
  for (int i = 0; i < 2000; ++i) detector.update(static_cast<float>(0.1 * noise.next()));
  FW_EXPECT_TRUE(detector.stable());
}

FW_TEST(ScalePipeline, TareZeroAndSpanCalibration) {
  ScalePipeline pipeline;
  Noise noise{9};
  // Empty pan reads 12000 counts; 1 count = 0.004 mg on this (unknown to the board) cell.
  auto run = [&](double load_mg, int ms) {
    for (int i = 0; i < ms; ++i) {
      const double counts = 12000.0 + load_mg / 0.004 + 2.0 * noise.next();
      pipeline.process(static_cast<std::int32_t>(std::lround(counts)));
    }
  };
  FW_EXPECT_EQ(pipeline.zero(), CalibrationResult::not_stable);  // no data yet
  run(0.0, 600);
  FW_ASSERT_TRUE(pipeline.reading().stable);
  FW_EXPECT_EQ(pipeline.zero(), CalibrationResult::ok);
  FW_EXPECT_NEAR(pipeline.calibration().offset_counts, 12000, 2);
  run(100.0, 800);
  FW_EXPECT_EQ(pipeline.calibrate_span(-5.0F), CalibrationResult::invalid_argument);
  FW_EXPECT_EQ(pipeline.calibrate_span(100.0F), CalibrationResult::ok);
  FW_EXPECT_NEAR(pipeline.calibration().gain_mg_per_count, 0.004, 2e-6);
  run(100.0, 800);
  FW_EXPECT_NEAR(pipeline.reading().filtered_mg, 100.0, 0.05);
  FW_EXPECT_EQ(pipeline.tare(), CalibrationResult::ok);
  run(130.0, 800);
  FW_EXPECT_NEAR(pipeline.reading().filtered_mg, 30.0, 0.05);
}

FW_TEST(ScalePipeline, RejectsAdcGlitchesBeforeTheyReachTheFilter) {
  ScalePipeline pipeline;
  for (int i = 0; i < 1000; ++i) {
    std::int32_t counts = 1000;
    if (i % 50 == 25) counts = 900000;  // single-sample SPI glitch
    pipeline.process(counts);
  }
  FW_EXPECT_EQ(pipeline.spikes_rejected(), 20U);
  FW_EXPECT_TRUE(pipeline.reading().stable);
  FW_EXPECT_NEAR(pipeline.reading().filtered_mg, (1000 - 0) * 0.01, 1e-3);
}
