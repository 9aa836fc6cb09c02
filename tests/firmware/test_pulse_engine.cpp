// Pulse timing to 0.1 ms and every limit of the vibration pulse engine.
#include <cmath>
#include <cstdint>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/pulse_engine.hpp"

using namespace granular::firmware;

namespace {

// Records every duty change with its time (the engine sets the PWM inside update()).
struct RecordingPwm final : PwmOutput {
  void set_duty(float d) override {
    if (changes < 64) {
      duty_at[changes] = d;
      time_at[changes] = now;
    }
    ++changes;
    duty = d;
  }
  float duty = -1.0F;
  std::uint64_t now = 0;
  float duty_at[64] = {};
  std::uint64_t time_at[64] = {};
  int changes = 0;
};

// Steps time in 10 us increments (finer than the 100 us resolution) and calls update().
void run_to(PulseEngine& engine, RecordingPwm& pwm, std::uint64_t& t, std::uint64_t until) {
  while (t < until) {
    t += 10;
    pwm.now = t;
    engine.update(t);
  }
}

}  // namespace

FW_TEST(PulseEngine, TrainEdgesAtExactTimes) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  std::uint64_t t = 1'000'000;
  pwm.now = t;
  pwm.changes = 0;
  FW_ASSERT_TRUE(engine.start_train(PulseTrain{0.6F, 2'500, 7'300, 3}, t) == PulseResult::ok);
  run_to(engine, pwm, t, 1'100'000);
  // on at 0, off at 2.5 ms, on at 9.8 ms, off at 12.3, on at 19.6, off at 22.1 ms.
  FW_ASSERT_TRUE(pwm.changes == 6);
  const std::uint64_t expected[6] = {0, 2'500, 9'800, 12'300, 19'600, 22'100};
  for (int i = 0; i < 6; ++i) {
    FW_EXPECT_EQ(pwm.time_at[i] - 1'000'000, expected[i]);
    FW_EXPECT_NEAR(pwm.duty_at[i], i % 2 == 0 ? 0.6 : 0.0, 1e-6);
  }
  FW_EXPECT_FALSE(engine.active());
  FW_EXPECT_EQ(engine.pulses_started(), 3U);
}

FW_TEST(PulseEngine, LateUpdatesDoNotShiftLaterEdges) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  FW_ASSERT_TRUE(engine.start_train(PulseTrain{0.5F, 1'000, 1'000, 10}, 0) == PulseResult::ok);
  engine.update(4'500);  // 2.5 periods late: pulse 3 is on
  FW_EXPECT_NEAR(engine.duty(), 0.5, 1e-6);
  FW_EXPECT_EQ(engine.next_edge_us(), 5'000U);
  engine.update(5'000);
  FW_EXPECT_NEAR(engine.duty(), 0.0, 1e-6);
  FW_EXPECT_EQ(engine.next_edge_us(), 6'000U);
}

FW_TEST(PulseEngine, TapsAndContinuousWithTimeout) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  std::uint64_t t = 0;
  FW_ASSERT_TRUE(engine.start_taps(0.8F, 2, t) == PulseResult::ok);
  run_to(engine, pwm, t, kTapOnTimeUs - 10);
  FW_EXPECT_NEAR(engine.duty(), 0.8, 1e-6);
  run_to(engine, pwm, t, kTapOnTimeUs);
  FW_EXPECT_NEAR(engine.duty(), 0.0, 1e-6);
  run_to(engine, pwm, t, 1'000'000);
  FW_EXPECT_EQ(engine.pulses_started(), 2U);
  FW_ASSERT_TRUE(engine.start_continuous(0.3F, 250'000, t) == PulseResult::ok);
  run_to(engine, pwm, t, 1'000'000 + 249'990);
  FW_EXPECT_NEAR(engine.duty(), 0.3, 1e-6);
  run_to(engine, pwm, t, 1'000'000 + 250'000);
  FW_EXPECT_NEAR(engine.duty(), 0.0, 1e-6);
  FW_EXPECT_FALSE(engine.active());
}

FW_TEST(PulseEngine, ImmediateStop) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  FW_ASSERT_TRUE(engine.start_continuous(0.4F, 5'000'000, 0) == PulseResult::ok);
  engine.update(100'000);
  FW_EXPECT_NEAR(pwm.duty, 0.4, 1e-6);
  engine.stop(100'050);
  FW_EXPECT_NEAR(pwm.duty, 0.0, 1e-6);  // inside the call, not at the next update
  FW_EXPECT_FALSE(engine.active());
  FW_EXPECT_EQ(engine.next_edge_us(), UINT64_MAX);
}

FW_TEST(PulseEngine, EveryLimitRefusesWithItsResultAndChangesNothing) {
  RecordingPwm pwm;
  PulseLimits limits;  // defaults: duty 0.9, on 200 ms, count 1000, continuous 10 s
  PulseEngine engine(pwm, limits);
  FW_ASSERT_TRUE(engine.start_continuous(0.2F, 1'000'000, 0) == PulseResult::ok);
  const std::uint64_t now = 10'000;
  engine.update(now);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.95F, 1'000, 1'000, 1}, now),
               PulseResult::duty_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.0F, 1'000, 1'000, 1}, now),
               PulseResult::duty_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{NAN, 1'000, 1'000, 1}, now),
               PulseResult::duty_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 200'100, 1'000'000, 1}, now),
               PulseResult::on_time_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 0, 1'000, 1}, now),
               PulseResult::on_time_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 1'050, 1'000, 1}, now),
               PulseResult::on_time_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 1'000, 10'000'100, 2}, now),
               PulseResult::off_time_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 1'000, 0, 2}, now),
               PulseResult::off_time_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 1'000, 1'000, 0}, now),
               PulseResult::count_out_of_range);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.5F, 1'000, 1'000, 1001}, now),
               PulseResult::count_out_of_range);
  FW_EXPECT_EQ(engine.start_continuous(0.5F, 0, now), PulseResult::timeout_out_of_range);
  FW_EXPECT_EQ(engine.start_continuous(0.5F, 10'000'001, now), PulseResult::timeout_out_of_range);
  FW_EXPECT_EQ(engine.start_continuous(0.95F, 1'000, now), PulseResult::duty_out_of_range);
  // Refusals left the running command alone (not clipped, not stopped).
  FW_EXPECT_NEAR(engine.duty(), 0.2, 1e-6);
  FW_EXPECT_TRUE(engine.active());
  // At the limits exactly: accepted.
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.9F, 200'000, 1'800'000, 2}, now), PulseResult::ok);
}

FW_TEST(PulseEngine, ThermalBudgetRefusesCommandsThatWouldExceedIt) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});  // average duty <= 0.5 over any 1 s
  // 0.9 duty, 100 ms on / 50 ms off: 7 pulses in a second = 0.63 average: refused.
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.9F, 100'000, 50'000, 20}, 0),
               PulseResult::thermal_budget);
  // Continuous at 0.6 for 2 s: 0.6 average: refused; for 0.5 s: 0.3 average: accepted.
  FW_EXPECT_EQ(engine.start_continuous(0.6F, 2'000'000, 0), PulseResult::thermal_budget);
  FW_EXPECT_EQ(engine.start_train(PulseTrain{0.9F, 100'000, 100'000, 3}, 0), PulseResult::ok);
  engine.update(600'000);  // 0.27 of the budget spent
  FW_EXPECT_NEAR(engine.window_energy_duty_us(), 0.9 * 300'000, 1.0);
  // Now 0.6 continuous for 0.5 s (0.3 s-equivalent) does not fit on top: refused.
  FW_EXPECT_EQ(engine.start_continuous(0.6F, 500'000, 600'000), PulseResult::thermal_busy);
  // Once the window has passed, it fits.
  engine.update(1'700'000);
  FW_EXPECT_NEAR(engine.window_energy_duty_us(), 0.0, 1.0);
  FW_EXPECT_EQ(engine.start_continuous(0.6F, 500'000, 1'700'000), PulseResult::ok);
  engine.update(2'200'000);
  FW_EXPECT_FALSE(engine.active());
  FW_EXPECT_EQ(engine.thermal_cutoffs(), 0U);
}

FW_TEST(PulseEngine, LongRunsNeverExceedTheBudgetInAnyWindow) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  // Repeatedly start the most the engine accepts and check the true sliding average.
  static float duty_per_ms[6000];
  std::uint64_t t = 0;
  int accepted = 0;
  for (int ms = 0; ms < 6000; ++ms) {
    t = static_cast<std::uint64_t>(ms) * 1000U;
    if (!engine.active() &&
        engine.start_train(PulseTrain{0.9F, 50'000, 10'000, 10}, t) == PulseResult::ok) {
      ++accepted;
    }
    engine.update(t);
    duty_per_ms[ms] = engine.duty();
  }
  double worst = 0.0;
  for (int start = 0; start + 1000 <= 6000; ++start) {
    double sum = 0.0;
    for (int i = 0; i < 1000; ++i) sum += static_cast<double>(duty_per_ms[start + i]);
    worst = sum / 1000.0 > worst ? sum / 1000.0 : worst;
  }
  FW_EXPECT_GT(accepted, 2);
  FW_EXPECT_LE(worst, 0.5 + 1e-3);
}

FW_TEST(PulseEngine, InhibitedRefusesAndStops) {
  RecordingPwm pwm;
  PulseEngine engine(pwm, PulseLimits{});
  FW_ASSERT_TRUE(engine.start_continuous(0.4F, 500'000, 0) == PulseResult::ok);
  engine.set_inhibited(true, 1'000);
  FW_EXPECT_NEAR(pwm.duty, 0.0, 1e-6);
  FW_EXPECT_EQ(engine.start_taps(0.5F, 1, 2'000), PulseResult::inhibited);
  engine.set_inhibited(false, 3'000);
  FW_EXPECT_EQ(engine.start_taps(0.5F, 1, 3'000), PulseResult::ok);
}

FW_TEST(PulseEngine, InvalidLimitsFallBackToDefaults) {
  RecordingPwm pwm;
  PulseLimits bad;
  bad.max_duty = 2.0F;
  PulseEngine engine(pwm, bad);
  FW_EXPECT_FALSE(engine.limits_valid());
  FW_EXPECT_NEAR(engine.limits().max_duty, PulseLimits{}.max_duty, 1e-6);
}
