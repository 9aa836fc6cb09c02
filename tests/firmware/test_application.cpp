// The application through the simulated board: host-heartbeat failsafe, watchdog policy
// and reset cause, calibration fallback at boot, ADC range, persistence of calibration.
#include <cstdint>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"

using namespace granular::firmware;
using namespace granular::firmware::sim;

namespace {
using granular::protocol::ErrorCode;
using granular::protocol::fault_bit;
using granular::protocol::HostState;
using granular::protocol::NodeState;
void enabling_heartbeat(Application& app, std::uint64_t t) {
  app.host_heartbeat(t, true, HostState::active);
}
}  // namespace

FW_TEST(Failsafe, MotorCommandsNeedAnEnablingHostHeartbeat) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  board.run_until(10'000);
  Application& app = board.application();
  FW_EXPECT_EQ(app.node_state(), NodeState::standby);
  FW_EXPECT_EQ(app.start_continuous(0.5F, 100'000, board.now_us()), PulseResult::inhibited);
  app.host_heartbeat(board.now_us(), false, HostState::idle);
  FW_EXPECT_EQ(app.start_continuous(0.5F, 100'000, board.now_us()), PulseResult::inhibited);
  enabling_heartbeat(app, board.now_us());
  FW_EXPECT_EQ(app.node_state(), NodeState::operational);
  FW_EXPECT_EQ(app.start_continuous(0.5F, 100'000, board.now_us()), PulseResult::ok);
  FW_EXPECT_EQ(app.faults().commands_refused, 2U);
  // actuators_enable = 0 (or host stopping) stops the motor at once.
  app.host_heartbeat(board.now_us() + 10, true, HostState::stopping);
  FW_EXPECT_NEAR(board.pwm_duty(), 0.0, 1e-6);
  FW_EXPECT_EQ(app.node_state(), NodeState::standby);
}

FW_TEST(Failsafe, MissingHeartbeatStopsMotorWithinTimeoutAndIsReportedUntilCleared) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  std::uint64_t t = 0;
  // Host heartbeats every 50 ms up to t = 1 s, motor running continuously.
  for (; t <= 1'000'000; t += 50'000) {
    board.run_until(t);
    enabling_heartbeat(app, t);
    if (t == 100'000) {
      FW_ASSERT_TRUE(app.start_continuous(0.5F, 5'000'000, t) == PulseResult::ok);
    }
  }
  FW_ASSERT_TRUE(board.pwm_duty() > 0.4F);
  const std::uint64_t last_heartbeat = 1'000'000;
  // The host hangs. At 200 ms after its last heartbeat the motor still runs; just after, not.
  board.run_until(last_heartbeat + 200'000);
  FW_EXPECT_GT(board.pwm_duty(), 0.4F);
  FW_EXPECT_EQ(app.node_state(), NodeState::operational);
  board.run_until(last_heartbeat + 200'001);
  FW_EXPECT_NEAR(board.pwm_duty(), 0.0, 1e-6);
  FW_EXPECT_EQ(app.node_state(), NodeState::failsafe);
  FW_EXPECT_EQ(app.faults().heartbeat_timeouts, 1U);
  FW_EXPECT_TRUE((app.latched_faults() & fault_bit(ErrorCode::heartbeat_lost)) != 0);
  FW_EXPECT_TRUE((app.active_faults() & fault_bit(ErrorCode::heartbeat_lost)) != 0);
  // Heartbeats resume: operational again, the motor does not restart by itself, and the
  // fault stays reported (latched) until the host clears it.
  board.run_until(1'500'000);
  enabling_heartbeat(app, 1'500'000);
  FW_EXPECT_EQ(app.node_state(), NodeState::operational);
  FW_EXPECT_NEAR(board.pwm_duty(), 0.0, 1e-6);
  FW_EXPECT_TRUE((app.active_faults() & fault_bit(ErrorCode::heartbeat_lost)) == 0);
  board.run_until(1'600'000);
  enabling_heartbeat(app, 1'600'000);
  FW_EXPECT_TRUE((app.latched_faults() & fault_bit(ErrorCode::heartbeat_lost)) != 0);
  app.clear_faults(fault_bit(ErrorCode::heartbeat_lost), 1'600'000);
  FW_EXPECT_TRUE((app.latched_faults() & fault_bit(ErrorCode::heartbeat_lost)) == 0);
  FW_EXPECT_EQ(app.start_taps(0.5F, 1, 8'000, 80'000, 0.0F, 1'600'000), PulseResult::ok);
  FW_EXPECT_EQ(app.faults().heartbeat_timeouts, 1U);  // counters never go back
}

FW_TEST(Failsafe, ClearIsRefusedWhileHeartbeatIsStillMissing) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  enabling_heartbeat(app, 0);
  board.run_until(300'000);
  FW_ASSERT_TRUE(app.node_state() == NodeState::failsafe);
  const std::uint16_t left = app.clear_faults(fault_bit(ErrorCode::heartbeat_lost), 300'000);
  FW_EXPECT_TRUE((left & fault_bit(ErrorCode::heartbeat_lost)) != 0);
  FW_EXPECT_EQ(app.node_state(), NodeState::failsafe);
}

FW_TEST(Failsafe, TimeoutIsConfigurableWithinRange) {
  PanModel pan(PanModelConfig{});
  SimulatedBoard board(pan, 1);
  Application& app = board.application();
  FW_EXPECT_EQ(app.host_heartbeat_timeout_ms(), 200U);
  FW_EXPECT_FALSE(app.set_host_heartbeat_timeout_ms(5));
  FW_EXPECT_FALSE(app.set_host_heartbeat_timeout_ms(60'000));
  FW_ASSERT_TRUE(app.set_host_heartbeat_timeout_ms(50));
  enabling_heartbeat(app, 0);
  board.run_until(50'000);
  FW_EXPECT_EQ(app.node_state(), NodeState::operational);
  board.run_until(51'000);
  FW_EXPECT_EQ(app.node_state(), NodeState::failsafe);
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
  board.run_until(700'000);  // 50 ms ADC timeout + 100 ms IWDG
  FW_EXPECT_EQ(board.resets(), 1U);
  FW_EXPECT_EQ(board.application().reset_cause(), ResetCause::watchdog);
  FW_EXPECT_TRUE((board.application().latched_faults() & fault_bit(ErrorCode::watchdog_reset)) !=
                 0);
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
  FW_EXPECT_FALSE(board.application().calibrated());
  FW_EXPECT_TRUE(
      (board.application().active_faults() & fault_bit(ErrorCode::calibration_invalid)) != 0);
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
