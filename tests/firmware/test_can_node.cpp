// The CAN node through the simulated board: an ack for every command, reports, heartbeat,
// telemetry rate, the failsafe over CAN with its emergency frame, malformed and unknown
// frames counted and never acted on, bus-off recovery, raw sample batches.
#include <cstdint>
#include <type_traits>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"
#include "granular/protocol/codec.hpp"

using namespace granular::firmware;
using namespace granular::firmware::sim;
namespace p = granular::protocol;

namespace {

constexpr std::uint8_t kNode = 3;

struct Bench {
  PanModel pan{PanModelConfig{}};
  SimulatedBoard board{pan, kNode};
  // Counts of what the board sent since the last drain, and the last of some kinds.
  int acks = 0, heartbeats = 0, telemetry = 0, settled = 0, emergencies = 0, raw_data = 0;
  int raw_headers = 0, identities = 0, filter_configs = 0, fault_statuses = 0, others = 0;
  p::Ack last_ack{};
  p::Emergency last_emergency{};
  p::BoardHeartbeat last_heartbeat{};
  p::FaultStatus last_fault_status{};
  p::FilterConfig last_filter_config{};
  p::ScaleSettled last_settled{};

  template <typename M>
  void send(const M& m, std::uint8_t node = kNode) {
    p::CanFrame f;
    FW_ASSERT_TRUE(p::encode(m, node, f) == p::Result::ok);
    board.deliver(f);
  }
  void heartbeat(bool enable = true) {
    p::HostHeartbeat hb;
    hb.host_state = p::HostState::active;
    hb.actuators_enable = enable;
    send(hb);
  }
  void drain() {
    p::CanFrame f;
    while (board.pop_transmit(f)) {
      const p::Result r = p::dispatch(f, [&](std::uint8_t node, const auto& m) {
        using M = std::remove_cvref_t<decltype(m)>;
        if (node != kNode) {
          ++others;
          return;
        }
        if constexpr (std::is_same_v<M, p::Ack>) {
          ++acks;
          last_ack = m;
        } else if constexpr (std::is_same_v<M, p::BoardHeartbeat>) {
          ++heartbeats;
          last_heartbeat = m;
        } else if constexpr (std::is_same_v<M, p::ScaleTelemetry>) {
          ++telemetry;
        } else if constexpr (std::is_same_v<M, p::ScaleSettled>) {
          ++settled;
          last_settled = m;
        } else if constexpr (std::is_same_v<M, p::Emergency>) {
          ++emergencies;
          last_emergency = m;
        } else if constexpr (std::is_same_v<M, p::RawSamplesHeader>) {
          ++raw_headers;
        } else if constexpr (std::is_same_v<M, p::RawSamplesData>) {
          ++raw_data;
        } else if constexpr (std::is_same_v<M, p::Identity>) {
          ++identities;
        } else if constexpr (std::is_same_v<M, p::FilterConfig>) {
          ++filter_configs;
          last_filter_config = m;
        } else if constexpr (std::is_same_v<M, p::FaultStatus>) {
          ++fault_statuses;
          last_fault_status = m;
        } else {
          ++others;
        }
      });
      if (r != p::Result::ok) ++others;
    }
  }
  void reset_counts() {
    drain();
    acks = heartbeats = telemetry = settled = emergencies = raw_data = raw_headers = 0;
    identities = filter_configs = fault_statuses = others = 0;
  }
  // Runs with host heartbeats every 100 ms (like the host's client).
  void run_with_heartbeats(std::uint64_t until_us, bool enable = true) {
    while (board.now_us() < until_us) {
      std::uint64_t next = (board.now_us() / 100'000 + 1) * 100'000;
      if (next > until_us) next = until_us;
      board.run_until(next);
      if (next % 100'000 == 0) heartbeat(enable);
      drain();
    }
  }
};

}  // namespace

FW_TEST(CanNode, HeartbeatAndTelemetryRates) {
  Bench b;
  b.reset_counts();
  b.board.run_until(1'000'000);
  b.drain();
  FW_EXPECT_NEAR(b.heartbeats, 10, 1);   // every 100 ms
  FW_EXPECT_NEAR(b.telemetry, 100, 1);   // 100 Hz default
  FW_EXPECT_EQ(b.settled, b.telemetry);  // ScaleSettled after each ScaleTelemetry
  FW_EXPECT_EQ(b.last_heartbeat.node_state, p::NodeState::standby);
  FW_EXPECT_EQ(b.others, 0);
}

FW_TEST(CanNode, EveryCommandIsAcknowledgedWithItsSequence) {
  Bench b;
  b.run_with_heartbeats(800'000);
  b.reset_counts();
  std::uint8_t seq = 10;
  int sent = 0;
  auto check = [&](p::MessageKind kind, p::Result expected, std::uint64_t wait_us = 1'000) {
    b.board.run_until(b.board.now_us() + wait_us);
    b.drain();
    ++sent;
    FW_EXPECT_EQ(b.acks, sent);
    FW_EXPECT_EQ(b.last_ack.command, p::descriptor(kind).function_code);
    FW_EXPECT_EQ(b.last_ack.sequence, seq);
    FW_EXPECT_EQ(b.last_ack.result, expected);
    ++seq;
  };
  b.send(p::IdentityRequest{seq});
  check(p::MessageKind::identity_request, p::Result::ok);
  FW_EXPECT_EQ(b.identities, 1);
  b.send(p::FilterConfigGet{seq});
  check(p::MessageKind::filter_config_get, p::Result::ok);
  FW_EXPECT_EQ(b.filter_configs, 1);
  b.send(p::FaultStatusRequest{seq});
  check(p::MessageKind::fault_status_request, p::Result::ok);
  FW_EXPECT_EQ(b.fault_statuses, 1);
  b.send(p::VibratePulseTrain{seq, 50, 100, 100, 3});
  check(p::MessageKind::vibrate_pulse_train, p::Result::ok);
  FW_EXPECT_GT(b.board.pwm_duty(), 0.4F);
  b.send(p::VibrateStop{seq});
  check(p::MessageKind::vibrate_stop, p::Result::ok);
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.0, 1e-6);
  b.send(p::VibrateTap{seq, 80, 3, 80, 100, 20});
  check(p::MessageKind::vibrate_tap, p::Result::ok);
  b.send(p::VibrateContinuous{seq, 30, 500});
  check(p::MessageKind::vibrate_continuous, p::Result::ok);
  // Firmware limits: duty 100 % > 90 %, 20 s continuous > 10 s: refused, not clipped.
  b.send(p::VibrateContinuous{seq, 100, 500});
  check(p::MessageKind::vibrate_continuous, p::Result::out_of_range);
  b.send(p::VibrateContinuous{seq, 30, 20'000});
  check(p::MessageKind::vibrate_continuous, p::Result::out_of_range);
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.3, 1e-6);  // the running command was left alone
  b.send(p::VibrateTap{seq, 80, 3, 1000, 100, 0});
  check(p::MessageKind::vibrate_tap, p::Result::out_of_range);
  // Tare and zero ack after a whole stability window of stable readings (200 ms).
  b.send(p::Tare{seq});
  check(p::MessageKind::tare, p::Result::ok, 300'000);
  b.send(p::Zero{seq});
  check(p::MessageKind::zero, p::Result::ok, 300'000);
  b.send(p::Calibrate{seq, 2, 100'000});
  check(p::MessageKind::calibrate, p::Result::out_of_range);
  b.send(p::ClearFaults{seq, 0x1FF});
  check(p::MessageKind::clear_faults, p::Result::ok);
  b.send(p::RawSamplesRequest{seq, 10});
  check(p::MessageKind::raw_samples_request, p::Result::ok);
  p::FilterConfigSet set;
  set.sequence = seq;
  set.window_samples = 300;
  set.stable_band_ug = 200;
  set.stable_hold_ms = 50;
  set.telemetry_period_ms = 20;
  b.send(set);
  check(p::MessageKind::filter_config_set, p::Result::ok);
  FW_EXPECT_EQ(b.last_filter_config.window_samples, 300);
  FW_EXPECT_EQ(b.last_filter_config.telemetry_period_ms, 20);
  FW_EXPECT_EQ(b.board.application().pipeline().config().stability.window_ms, 300);
  FW_EXPECT_NEAR(b.board.application().pipeline().config().stability.max_range_mg, 0.2, 1e-6);
}

FW_TEST(CanNode, VibrationWithoutEnablingHeartbeatIsRefused) {
  Bench b;
  b.board.run_until(100'000);
  b.reset_counts();
  b.send(p::VibrateContinuous{7, 30, 500});
  b.drain();
  FW_EXPECT_EQ(b.last_ack.result, p::Result::actuators_disabled);
  b.heartbeat(false);
  b.send(p::VibrateContinuous{8, 30, 500});
  b.drain();
  FW_EXPECT_EQ(b.last_ack.result, p::Result::actuators_disabled);
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.0, 1e-6);
}

FW_TEST(CanNode, TwoPointCalibrationOverCan) {
  PanModelConfig pc;
  pc.gain_mg_per_count = 0.004;  // the cell differs from the board's default 0.01
  PanModel pan(pc);
  SimulatedBoard board(pan, kNode);
  auto ack_of = [&](auto command) {
    p::CanFrame f;
    if (p::encode(command, kNode, f) != p::Result::ok) return p::Ack{};
    board.deliver(f);
    for (int i = 0; i < 3000; ++i) {
      board.run_until(board.now_us() + 1'000);
      p::CanFrame out;
      while (board.pop_transmit(out)) {
        p::Ack a;
        if (p::decode(out, a) == p::Result::ok) return a;
      }
    }
    return p::Ack{};
  };
  board.run_until(500'000);
  const p::Ack first = ack_of(p::Calibrate{1, 1, 0});
  FW_EXPECT_EQ(first.result, p::Result::ok);
  pan.set_load_mg(200.0);
  board.run_until(board.now_us() + 10);
  const p::Ack second = ack_of(p::Calibrate{2, 2, 200'000});  // waits for the pan to settle
  FW_EXPECT_EQ(second.result, p::Result::ok);
  FW_EXPECT_NEAR(second.detail, 250'000, 300);  // counts per gram = 1000 / 0.004
  board.run_until(board.now_us() + 500'000);
  FW_EXPECT_NEAR(board.application().reading().filtered_mg, 200.0, 0.1);
  FW_EXPECT_TRUE(board.application().calibrated());
  // The same points again: calibration_invalid (no span).
  FW_EXPECT_EQ(ack_of(p::Calibrate{3, 1, 0}).result, p::Result::ok);
  FW_EXPECT_EQ(ack_of(p::Calibrate{4, 2, 100'000}).result, p::Result::calibration_invalid);
}

FW_TEST(CanNode, TareWaitsForStabilityAndTimesOutWithNotStable) {
  Bench b;
  b.board.run_until(50'000);  // the reading is not stable yet
  b.reset_counts();
  b.send(p::Tare{5});
  b.board.run_until(60'000);
  b.drain();
  FW_EXPECT_EQ(b.acks, 0);  // not yet: waits for stable
  b.send(p::Zero{6});
  b.drain();
  FW_EXPECT_EQ(b.last_ack.result, p::Result::busy);
  b.board.run_until(1'000'000);
  b.drain();
  FW_EXPECT_EQ(b.last_ack.sequence, 5);
  FW_EXPECT_EQ(b.last_ack.result, p::Result::ok);
  // A pan that never settles (a load ramping) answers not_stable after ~3 s.
  b.reset_counts();
  b.send(p::Tare{9});
  for (int i = 0; i < 3000 && b.acks == 0; ++i) {
    b.pan.set_load_mg(static_cast<double>(i) * 0.05);
    b.board.run_until(b.board.now_us() + 1'000);
    b.drain();
  }
  FW_EXPECT_EQ(b.last_ack.sequence, 9);
  FW_EXPECT_EQ(b.last_ack.result, p::Result::not_stable);
}

FW_TEST(CanNode, FailsafeOverCanSendsOneEmergencyAndReportsUntilCleared) {
  Bench b;
  b.run_with_heartbeats(500'000);
  b.send(p::VibrateContinuous{1, 40, 5'000});
  b.drain();
  FW_ASSERT_TRUE(b.last_ack.result == p::Result::ok);
  b.reset_counts();
  b.board.run_until(1'000'000);  // no heartbeats: the host hung at t = 0.5 s
  b.drain();
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.0, 1e-6);
  FW_EXPECT_EQ(b.emergencies, 1);
  FW_EXPECT_EQ(b.last_emergency.error_code, p::ErrorCode::heartbeat_lost);
  FW_EXPECT_EQ(b.last_heartbeat.node_state, p::NodeState::failsafe);
  FW_EXPECT_FALSE(b.last_heartbeat.actuators_enabled);
  b.run_with_heartbeats(1'300'000);
  b.send(p::FaultStatusRequest{2});
  b.drain();
  FW_EXPECT_EQ(b.last_heartbeat.node_state, p::NodeState::operational);
  FW_EXPECT_TRUE(
      (b.last_fault_status.latched_faults & p::fault_bit(p::ErrorCode::heartbeat_lost)) != 0);
  FW_EXPECT_EQ(b.last_fault_status.heartbeat_timeouts, 1);
  b.send(p::ClearFaults{3, p::fault_bit(p::ErrorCode::heartbeat_lost)});
  b.send(p::FaultStatusRequest{4});
  b.drain();
  FW_EXPECT_TRUE(
      (b.last_fault_status.latched_faults & p::fault_bit(p::ErrorCode::heartbeat_lost)) == 0);
}

FW_TEST(CanNode, MalformedFramesAreCountedAndAnsweredNeverActedOn) {
  Bench b;
  b.run_with_heartbeats(300'000);
  b.reset_counts();
  p::CanFrame f;
  FW_ASSERT_TRUE(p::encode(p::VibrateContinuous{42, 30, 500}, kNode, f) == p::Result::ok);
  f.length = 3;  // wrong length
  b.board.deliver(f);
  b.drain();
  FW_EXPECT_EQ(b.last_ack.result, p::Result::wrong_length);
  FW_EXPECT_EQ(b.last_ack.sequence, 42);
  FW_ASSERT_TRUE(p::encode(p::VibrateContinuous{43, 30, 500}, kNode, f) == p::Result::ok);
  f.data[1] = 0;  // duty 0 %: out of the signal's range
  b.board.deliver(f);
  b.drain();
  FW_EXPECT_EQ(b.last_ack.result, p::Result::out_of_range);
  FW_EXPECT_EQ(b.board.application().faults().can_malformed, 2U);
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.0, 1e-6);  // neither was acted on
}

FW_TEST(CanNode, UnknownFramesAreCountedDroppedAndNeverAcknowledged) {
  Bench b;
  b.run_with_heartbeats(300'000);
  b.reset_counts();
  p::CanFrame f;
  f.id = static_cast<std::uint16_t>((0x7E << 4) | kNode);  // no such function code
  f.length = 8;
  b.board.deliver(f);
  p::CanFrame boards_own;  // a board-to-host message with our id (e.g. a duplicate node)
  FW_ASSERT_TRUE(p::encode(p::BoardHeartbeat{}, kNode, boards_own) == p::Result::ok);
  b.board.deliver(boards_own);
  p::CanFrame other_node;
  FW_ASSERT_TRUE(p::encode(p::VibrateContinuous{1, 30, 500}, kNode + 1, other_node) ==
                 p::Result::ok);
  b.board.deliver(other_node);  // for another board: ignored, not counted
  b.board.run_until(b.board.now_us() + 1'000);
  b.drain();
  FW_EXPECT_EQ(b.acks, 0);
  FW_EXPECT_EQ(b.board.application().faults().can_unknown, 2U);
  FW_EXPECT_NEAR(b.board.pwm_duty(), 0.0, 1e-6);
  b.send(p::FaultStatusRequest{9});
  b.drain();
  FW_EXPECT_GE(b.last_fault_status.can_errors, 2);
}

FW_TEST(CanNode, BusOffIsRecoveredAndReported) {
  Bench b;
  b.run_with_heartbeats(300'000);
  b.reset_counts();
  b.board.force_bus_off(2'000);
  b.board.run_until(305'000);
  b.drain();
  FW_EXPECT_TRUE(b.board.bus_off());
  FW_EXPECT_EQ(b.heartbeats + b.telemetry, 0);  // nothing goes out while bus-off
  b.run_with_heartbeats(400'000);
  FW_EXPECT_FALSE(b.board.bus_off());
  FW_EXPECT_EQ(b.board.application().faults().can_bus_off, 1U);
  FW_EXPECT_EQ(b.emergencies, 1);
  FW_EXPECT_EQ(b.last_emergency.error_code, p::ErrorCode::can_bus_off);
  FW_EXPECT_GT(b.telemetry, 5);  // and telemetry resumed
}

FW_TEST(CanNode, RawSampleBatch) {
  Bench b;
  b.board.run_until(100'000);
  b.reset_counts();
  b.send(p::RawSamplesRequest{1, 101});
  b.board.run_until(400'000);
  b.drain();
  FW_EXPECT_EQ(b.raw_headers, 1);
  FW_EXPECT_EQ(b.raw_data, 51);  // ceil(101 / 2)
}

FW_TEST(CanNode, SettledEstimateIsSentAndConverges) {
  Bench b;
  b.board.run_until(1'000'000);
  const double before_mg = static_cast<double>(b.board.application().reading().filtered_mg);
  b.pan.set_load_mg(50.0);
  b.board.run_until(1'400'000);  // the pan is still swinging (settles in ~1.7 s)
  b.drain();
  FW_EXPECT_TRUE(b.last_settled.valid);
  FW_EXPECT_TRUE(b.last_settled.converged);
  FW_EXPECT_NEAR(b.last_settled.settled_mass_ug, (before_mg + 50.0) * 1000.0, 100);
  FW_EXPECT_GE(b.last_settled.confidence_pct, 80);
}
