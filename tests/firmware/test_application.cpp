// The application through the simulated board: host-heartbeat failsafe, watchdog policy
// and reset cause, calibration fallback at boot, ADC range, persistence of calibration.
#include <cstdint>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"

using namespace granular::firmware;
using namespace granular::firmware::sim;

FW_TEST(Failsafe, MotorCommandsNeedAFreshHostHeartbeat) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  board.run_until(10'000);
  Application& app = board.application();
  FW_EXPECT_EQ(app.start_continuous(0.5F, 100'000, board.now_us()), PulseResult::inhibited);
  app.host_heartbeat(board.now_us());
  FW_EXPECT_EQ(app.start_continuous(0.5F, 100'000, board.now_us()), PulseResult::ok);
  FW_EXPECT_EQ(app.faults().commands_refused, 1U);
}

FW_TEST(Failsafe, MissingHeartbeatStopsMotorWithinTimeoutAndLatchesUntilCleared) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  std::uint64_t t = 0;
  // Host heartbeats every 50 ms up to t = 1 s, motor running continuously.
  for (; t <= 1'000'000; t += 50'000) {
    board.run_until(t);
    app.host_heartbeat(t);
    if (t == 100'000) {
      FW_ASSERT_TRUE(app.start_continuous(0.5F, 5'000'000, t) == PulseResult::ok);
    }
  }
  FW_ASSERT_TRUE(board.pwm_duty() > 0.4F);
  const std::uint64_t last_heartbeat = 1'000'000;
  // The host hangs. At 200 ms after its last heartbeat the motor still runs; just after, not.
  board.run_until(last_heartbeat + 200'000);
  FW_EXPECT_GT(board.pwm_duty(), 0.4F);
  FW_EXPECT_FALSE(app.failsafe_latched());
  board.run_until(last_heartbeat + 200'001);
  FW_EXPECT_NEAR(board.pwm_duty(), 0.0, 1e-6);
  FW_EXPECT_TRUE(app.failsafe_latched());
  FW_EXPECT_EQ(app.faults().heartbeat_timeouts, 1U);
  // Heartbeats resume: still latched, commands refused, until cleared.
  board.run_until(1'500'000);
  app.host_heartbeat(1'500'000);
  FW_EXPECT_TRUE(app.failsafe_latched());
  FW_EXPECT_EQ(app.start_taps(0.5F, 1, 1'500'000), PulseResult::inhibited);
  FW_EXPECT_TRUE(app.clear_failsafe(1'500'000));
  FW_EXPECT_FALSE(app.failsafe_latched());
  FW_EXPECT_EQ(app.start_taps(0.5F, 1, 1'500'000), PulseResult::ok);
  FW_EXPECT_EQ(app.faults().heartbeat_timeouts, 1U);  // counters never go back
}

FW_TEST(Failsafe, ClearIsRefusedWhileHeartbeatIsStillMissing) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  app.host_heartbeat(0);
  board.run_until(300'000);
  FW_ASSERT_TRUE(app.failsafe_latched());
  FW_EXPECT_FALSE(app.clear_failsafe(300'000));
  FW_EXPECT_TRUE(app.failsafe_latched());
}

FW_TEST(Failsafe, TimeoutIsConfigurableWithinRange) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  FW_EXPECT_EQ(app.host_heartbeat_timeout_ms(), 200U);
  FW_EXPECT_FALSE(app.set_host_heartbeat_timeout_ms(5));
  FW_EXPECT_FALSE(app.set_host_heartbeat_timeout_ms(60'000));
  FW_ASSERT_TRUE(app.set_host_heartbeat_timeout_ms(50));
  app.host_heartbeat(0);
  board.run_until(50'000);
  FW_EXPECT_FALSE(app.failsafe_latched());
  board.run_until(51'000);
  FW_EXPECT_TRUE(app.failsafe_latched());
}

FW_TEST(Watchdog, StalledAdcWithholdsFeedingAndTheResetCauseIsReported) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  board.run_until(500'000);
  FW_EXPECT_EQ(board.resets(), 0U);
  FW_EXPECT_EQ(board.application().reset_cause(), ResetCause::power_on);
  board.set_adc_stalled(true);
  board.run_until(540'000);
  FW_EXPECT_EQ(board.resets(), 0U);  // within the ADC timeout: still fed
  FW_EXPECT_TRUE(board.application().adc_healthy());
  board.run_until(700'000);           // 50 ms ADC timeout + 100 ms IWDG
  FW_EXPECT_EQ(board.resets(), 1U);
  FW_EXPECT_EQ(board.application().reset_cause(), ResetCause::watchdog);
  board.set_adc_stalled(false);
  board.run_until(2'000'000);
  FW_EXPECT_EQ(board.resets(), 1U);
  FW_EXPECT_TRUE(board.application().adc_healthy());
}

FW_TEST(Calibration, CorruptPageFallsBackToDefaultsAndIsCounted) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  FW_EXPECT_EQ(board.application().calibration_status(), CalibrationLoadStatus::blank);
  FW_EXPECT_EQ(board.application().faults().calibration_invalid, 1U);
  board.run_until(800'000);
  FW_ASSERT_TRUE(board.application().zero() == CalibrationResult::ok);
  board.reset(ResetCause::software);
  FW_EXPECT_EQ(board.application().calibration_status(), CalibrationLoadStatus::ok);
  FW_EXPECT_NEAR(board.application().persistent_calibration().scale.offset_counts, 12'000, 3);
  board.flash_page()[9] ^= 0x01;
  board.reset(ResetCause::pin);
  FW_EXPECT_EQ(board.application().calibration_status(), CalibrationLoadStatus::bad_crc);
  FW_EXPECT_EQ(board.application().persistent_calibration().scale.offset_counts, 0);
  FW_EXPECT_EQ(board.application().faults().calibration_invalid, 1U);
}

FW_TEST(Application, SamplesOutsideTwentyFourBitsAreCountedAndIgnored) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  board.run_until(500'000);
  Application& app = board.application();
  const std::uint32_t before = app.pipeline().samples_processed();
  app.on_adc_sample(1 << 23, 500'100);
  app.on_adc_sample(-(1 << 23) - 1, 500'200);
  FW_EXPECT_EQ(app.faults().adc_out_of_range, 2U);
  FW_EXPECT_EQ(app.pipeline().samples_processed(), before);
}

FW_TEST(Application, ReadsTheStandInPanInMilligrams) {
  PanModelConfig pc;
  pc.initial_load_mg = 0.0;
  PanModel pan(pc);
  SimulatedBoard board(pan, 1);
  board.run_until(600'000);
  Application& app = board.application();
  FW_ASSERT_TRUE(app.zero() == CalibrationResult::ok);
  pan.set_load_mg(75.0);
  board.run_until(3'000'000);
  FW_EXPECT_TRUE(app.reading().stable);
  FW_EXPECT_NEAR(app.reading().filtered_mg, 75.0, 0.05);  // default gain matches the pan's
  FW_EXPECT_TRUE(app.reading().settled_valid);
  FW_EXPECT_NEAR(app.reading().settled_mg, 75.0, 0.05);
}
