// The settled-value estimator on the stand-in pan: it converges long before the pan comes
// to rest, is never valid while the load is changing, and restarts on new disturbances.
#include <cmath>
#include <cstdint>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/settled_estimator.hpp"
#include "granular/firmware/sim/pan_model.hpp"

using namespace granular::firmware;
using granular::firmware::sim::PanModel;
using granular::firmware::sim::PanModelConfig;

namespace {

struct StepRun {
  int estimate_within_ms = -1;   // estimate valid and within tolerance, and stays so
  int stable_within_ms = -1;     // stable flag and filtered within tolerance, and stays so
  bool valid_and_wrong = false;  // estimator valid but more than 4x the tolerance off
};

StepRun step_response(double from_mg, double to_mg, double tolerance_mg, std::uint64_t seed) {
  PanModelConfig pc;
  pc.seed = seed;
  pc.initial_load_mg = from_mg;
  PanModel pan(pc);
  ScalePipeline pipeline;
  Calibration cal;
  cal.offset_counts = pc.offset_counts;
  cal.gain_mg_per_count = static_cast<float>(pc.gain_mg_per_count);
  pipeline.set_calibration(cal);
  std::uint64_t t = 0;
  for (int i = 0; i < 1000; ++i) pipeline.process(pan.sample_counts(t += 1000));
  pan.set_load_mg(to_mg);
  StepRun run;
  for (int ms = 0; ms < 4000; ++ms) {
    pipeline.process(pan.sample_counts(t += 1000));
    const ScaleReading r = pipeline.reading();
    const bool est_ok =
        r.settled_valid && std::fabs(static_cast<double>(r.settled_mg) - to_mg) <= tolerance_mg;
    // The old fit stays valid until the pan has moved by the restart threshold for
    // kRestartRun samples (about 10 ms after a 50 mg step, 40 ms after a 1 mg step); after
    // that it must never be wrong.
    if (ms >= 50 && r.settled_valid &&
        std::fabs(static_cast<double>(r.settled_mg) - to_mg) > 4.0 * tolerance_mg) {
      run.valid_and_wrong = true;
    }
    if (est_ok && run.estimate_within_ms < 0) run.estimate_within_ms = ms;
    if (!est_ok) run.estimate_within_ms = -1;
    const bool stable_ok =
        r.stable && std::fabs(static_cast<double>(r.filtered_mg) - to_mg) <= tolerance_mg;
    if (stable_ok && run.stable_within_ms < 0) run.stable_within_ms = ms;
    if (!stable_ok) run.stable_within_ms = -1;
  }
  return run;
}

}  // namespace

FW_TEST(SettledEstimator, ConvergesAtLeastTwiceSoonerThanWaitingForStable) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const StepRun run = step_response(1000.0, 1050.0, 0.1, seed);
    FW_ASSERT_TRUE(run.estimate_within_ms >= 0);
    FW_ASSERT_TRUE(run.stable_within_ms >= 0);
    FW_EXPECT_LT(2 * run.estimate_within_ms, run.stable_within_ms);
    FW_EXPECT_FALSE(run.valid_and_wrong);
  }
}

FW_TEST(SettledEstimator, SmallAndNegativeSteps) {
  const StepRun down = step_response(2000.0, 1800.0, 0.1, 4);
  FW_EXPECT_GE(down.estimate_within_ms, 0);
  FW_EXPECT_FALSE(down.valid_and_wrong);
  const StepRun small = step_response(500.0, 501.0, 0.1, 5);
  FW_EXPECT_GE(small.estimate_within_ms, 0);
  FW_EXPECT_FALSE(small.valid_and_wrong);
}

FW_TEST(SettledEstimator, NeverValidDuringARamp) {
  PanModelConfig pc;
  PanModel pan(pc);
  SettledEstimator estimator;
  FW_ASSERT_TRUE(estimator.configure(SettledEstimatorConfig{}));
  std::uint64_t t = 0;
  int valid_ms = 0;
  for (int ms = 0; ms < 2000; ++ms) {
    pan.set_load_mg(0.05 * ms);  // 50 mg/s, material pouring in
    const double mg = (pan.sample_counts(t += 1000) - pc.offset_counts) * pc.gain_mg_per_count;
    estimator.update(static_cast<float>(mg));
    if (ms > 200 && estimator.valid()) ++valid_ms;
  }
  FW_EXPECT_EQ(valid_ms, 0);
  FW_EXPECT_GT(estimator.restarts(), 10U);
}

FW_TEST(SettledEstimator, ImpulseRestartsTheFitAndItRecovers) {
  PanModelConfig pc;
  pc.initial_load_mg = 300.0;
  PanModel pan(pc);
  SettledEstimator estimator;
  FW_ASSERT_TRUE(estimator.configure(SettledEstimatorConfig{}));
  std::uint64_t t = 0;
  auto feed = [&] {
    const double mg = (pan.sample_counts(t += 1000) - pc.offset_counts) * pc.gain_mg_per_count;
    estimator.update(static_cast<float>(mg));
  };
  for (int ms = 0; ms < 1000; ++ms) feed();
  FW_ASSERT_TRUE(estimator.valid());
  FW_EXPECT_NEAR(estimator.estimate_mg(), 300.0, 0.05);
  const std::uint32_t restarts = estimator.restarts();
  pan.kick(200.0);  // a grain hitting the pan: velocity kick of 200 mg/s
  for (int ms = 0; ms < 20; ++ms) feed();
  FW_EXPECT_GT(estimator.restarts(), restarts);
  for (int ms = 0; ms < 600; ++ms) feed();
  FW_EXPECT_TRUE(estimator.valid());
  FW_EXPECT_NEAR(estimator.estimate_mg(), 300.0, 0.1);
}

FW_TEST(SettledEstimator, RefusesInvalidConfiguration) {
  SettledEstimator estimator;
  SettledEstimatorConfig c;
  c.pan_damping = 1.5F;
  FW_EXPECT_FALSE(estimator.configure(c));
  c = SettledEstimatorConfig{};
  c.pan_natural_hz = NAN;
  FW_EXPECT_FALSE(estimator.configure(c));
  c = SettledEstimatorConfig{};
  c.max_standard_error_mg = 0.0F;
  FW_EXPECT_FALSE(estimator.configure(c));
  FW_EXPECT_TRUE(estimator.configure(SettledEstimatorConfig{}));
  estimator.update(NAN);
  FW_EXPECT_EQ(estimator.samples_since_restart(), 0U);
}
