// EndEffectorClient against a scripted fake board on an in-memory bus and a VirtualClock.
#include <gtest/gtest.h>

#include "fake_board.hpp"
#include "granular/can/in_memory_bus.hpp"
#include "granular/common/errors.hpp"
#include "granular/endeffector/end_effector_client.hpp"

namespace granular::endeffector {
namespace {

using test::FakeBoard;
namespace p = protocol;
using namespace std::chrono_literals;

struct Rig {
  VirtualClock clock;
  std::shared_ptr<can::InMemoryHub> hub = can::InMemoryHub::create("mem:test");
  std::unique_ptr<can::InMemoryBus> host_bus = hub->endpoint();
  std::unique_ptr<can::InMemoryBus> board_bus = hub->endpoint();
  FakeBoard board{clock, *board_bus, 1};
  EndEffectorClient client{clock, *host_bus, 1};
};

template <typename M>
M last_command(const FakeBoard& board) {
  for (auto it = board.commands.rbegin(); it != board.commands.rend(); ++it) {
    M m;
    if (p::decode(*it, m) == p::Result::ok) return m;
  }
  ADD_FAILURE() << "board never received " << p::descriptor(M::kKind).name;
  return M{};
}

TEST(EndEffectorClient, ConnectReadsIdentityAndStartsTheHeartbeat) {
  Rig rig;
  const BoardIdentity id = rig.client.connect();
  EXPECT_TRUE(rig.client.connected());
  EXPECT_EQ(id.firmware_minor, 3);
  EXPECT_EQ(id.firmware_patch, 7);
  EXPECT_EQ(id.protocol_major, p::kProtocolVersionMajor);
  EXPECT_EQ(id.protocol_minor, 4) << "a different minor version is accepted";
  EXPECT_EQ(id.board_kind, p::BoardKind::simulated);
  EXPECT_EQ(id.board_serial, 321);
  const unsigned before = rig.board.host_heartbeats;
  rig.clock.sleep_for(1s);
  constexpr unsigned per_second = 1000U / p::kHostHeartbeatPeriodMs;
  EXPECT_GE(rig.board.host_heartbeats - before, per_second - 1U);
  EXPECT_LE(rig.board.host_heartbeats - before, per_second + 1U);
  EXPECT_FALSE(rig.board.actuators_enable) << "actuators stay disabled until asked";
  EXPECT_TRUE(rig.client.board_alive());
}

TEST(EndEffectorClient, RefusesADifferentMajorVersionWithBothVersionsInTheMessage) {
  Rig rig;
  rig.board.protocol_major = p::kProtocolVersionMajor + 1;
  try {
    rig.client.connect();
    FAIL() << "connected to an incompatible board";
  } catch (const CellFault& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("protocol " + std::to_string(p::kProtocolVersionMajor + 1) + ".4"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("this host speaks " + std::to_string(p::kProtocolVersionMajor) + "."),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("node 1"), std::string::npos) << what;
  }
  EXPECT_FALSE(rig.client.connected());
  const unsigned before = rig.board.host_heartbeats;
  rig.clock.sleep_for(1s);
  EXPECT_EQ(rig.board.host_heartbeats, before) << "no heartbeat to a refused board";
}

TEST(EndEffectorClient, RefusesFirmwareOlderThanTheMinimumAndNamesIt) {
  Rig rig;
  rig.board.firmware_minor = 1;  // 0.1.7: before the calibration page over CAN
  try {
    rig.client.connect();
    FAIL() << "connected to a board with too old a firmware";
  } catch (const CellFault& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("firmware 0.1.7, older than 0.2.0"), std::string::npos) << what;
    EXPECT_NE(what.find("--target flash"), std::string::npos) << what;
  }
  EXPECT_FALSE(rig.client.connected());
  rig.board.firmware_minor = 2;
  EXPECT_NO_THROW(rig.client.connect()) << "the minimum itself is accepted";
}

TEST(EndEffectorClient, ConnectToASilentBoardTimesOutClearly) {
  Rig rig;
  rig.board.silent = true;
  EXPECT_THROW(
      {
        try {
          rig.client.connect();
        } catch (const CellFault& e) {
          EXPECT_NE(std::string(e.what()).find("no acknowledgement"), std::string::npos)
              << e.what();
          throw;
        }
      },
      CellFault);
}

TEST(EndEffectorClient, CommandsReturnTypedResults) {
  Rig rig;
  rig.client.connect();
  EXPECT_TRUE(rig.client.tare().ok());
  EXPECT_TRUE(rig.client.zero().ok());
  rig.board.results[p::MessageKind::tare] = p::Result::not_stable;
  const CommandResult refused = rig.client.tare();
  EXPECT_EQ(refused.status, CommandStatus::rejected);
  EXPECT_EQ(refused.board_result, p::Result::not_stable);
  EXPECT_NE(refused.message.find("not_stable"), std::string::npos) << refused.message;

  rig.board.ignore[p::MessageKind::zero] = true;
  const Nanoseconds t0 = rig.clock.now();
  const CommandResult lost = rig.client.zero();
  EXPECT_EQ(lost.status, CommandStatus::timeout);
  EXPECT_GE(rig.clock.now() - t0, ClientTimeouts{}.settling_ack);
  EXPECT_NE(lost.message.find("no acknowledgement"), std::string::npos);
  // After a timeout the client goes on working.
  EXPECT_TRUE(rig.client.stop_vibration().ok());
}

TEST(EndEffectorClient, CalibrationSendsTheReferenceMassAndReturnsTheGain) {
  Rig rig;
  rig.client.connect();
  rig.board.calibrate_gain = 83886;
  EXPECT_TRUE(rig.client.calibrate_point(1, 0.0).ok());
  const CommandResult second = rig.client.calibrate_point(2, 100000.0);  // 100 g
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.detail, 83886);
  const auto sent = last_command<p::Calibrate>(rig.board);
  EXPECT_EQ(sent.point, 2);
  EXPECT_EQ(sent.reference_mass_ug, 100000000);
  EXPECT_THROW(rig.client.calibrate_point(3, 1.0), std::invalid_argument);
  EXPECT_THROW(rig.client.calibrate_point(2, -1.0), std::invalid_argument);
}

TEST(EndEffectorClient, VibrationNeedsEnabledActuatorsAndIsEncodedAsAsked) {
  Rig rig;
  rig.client.connect();
  PulseTrain train{.duty_0_1 = 0.8, .on_time_ms = 2.5, .off_time_ms = 100.0, .count = 3};
  const CommandResult refused = rig.client.vibrate_pulse_train(train);
  EXPECT_EQ(refused.status, CommandStatus::rejected);
  EXPECT_EQ(refused.board_result, p::Result::actuators_disabled);

  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(5ms);
  ASSERT_TRUE(rig.client.vibrate_pulse_train(train).ok());
  const auto pt = last_command<p::VibratePulseTrain>(rig.board);
  EXPECT_EQ(pt.duty_pct, 80);
  EXPECT_EQ(pt.on_time_100us, 25);
  EXPECT_EQ(pt.off_time_100us, 1000);
  EXPECT_EQ(pt.count, 3);

  ASSERT_TRUE(rig.client
                  .vibrate_tap({.duty_0_1 = 1.0,
                                .tap_count = 5,
                                .tap_on_ms = 4.0,
                                .tap_period_ms = 80,
                                .decay_0_1 = 0.2})
                  .ok());
  const auto tap = last_command<p::VibrateTap>(rig.board);
  EXPECT_EQ(tap.tap_count, 5);
  EXPECT_EQ(tap.tap_on_100us, 40);
  EXPECT_EQ(tap.tap_period_ms, 80);
  EXPECT_EQ(tap.decay_pct, 20);

  ASSERT_TRUE(rig.client.vibrate_continuous(0.5, 1500ms).ok());
  EXPECT_EQ(last_command<p::VibrateContinuous>(rig.board).timeout_ms, 1500);
  EXPECT_TRUE(rig.client.stop_vibration().ok());

  EXPECT_THROW(rig.client.vibrate_continuous(0.5, 0ms), std::invalid_argument);
  EXPECT_THROW(rig.client.vibrate_continuous(0.5, 61s), std::invalid_argument);
  EXPECT_THROW(rig.client.vibrate_continuous(0.0, 1s), std::invalid_argument);
  EXPECT_THROW(rig.client.vibrate_continuous(1.2, 1s), std::invalid_argument);
  train.on_time_ms = 0.01;
  EXPECT_THROW(rig.client.vibrate_pulse_train(train), std::invalid_argument);
  EXPECT_THROW(rig.client.vibrate_tap({.tap_on_ms = 10.0, .tap_period_ms = 1}),
               std::invalid_argument);
}

TEST(EndEffectorClient, TelemetryAndSettledEstimate) {
  Rig rig;
  rig.client.connect();
  rig.board.mass_mg = 1234.567;
  rig.board.stable = false;
  auto t = rig.client.wait_for_telemetry(100ms);
  ASSERT_TRUE(t);
  EXPECT_NEAR(t->mass_mg, 1234.567, 1e-9);
  EXPECT_FALSE(t->stable);
  EXPECT_FALSE(rig.client.wait_for_stable(300ms)) << "never stable within the timeout";
  rig.board.stable = true;
  rig.board.mass_mg = 50.25;
  auto s = rig.client.wait_for_stable(300ms);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->mass_mg, 50.25, 1e-9);
  auto settled = rig.client.latest_settled();
  ASSERT_TRUE(settled);
  EXPECT_TRUE(settled->valid);
  EXPECT_NEAR(settled->settled_mass_mg, 50.25, 1e-9);
  EXPECT_EQ(rig.client.telemetry_frames_lost(), 0u);
}

TEST(EndEffectorClient, TelemetryKeepsFlowingWhileTheOwnerSleeps) {
  Rig rig;
  rig.client.connect();
  unsigned frames = 0;
  rig.client.on_telemetry([&](const Telemetry&) { ++frames; });
  rig.clock.sleep_for(1s);  // the heartbeat activity drains the bus
  EXPECT_GE(frames, 95u);   // 100 Hz, the protocol's default telemetry rate
  EXPECT_LE(frames, 101u);
}

TEST(EndEffectorClient, FilterConfigurationRoundTrips) {
  Rig rig;
  rig.client.connect();
  const auto initial = rig.client.get_filter_config();
  ASSERT_TRUE(initial.ok());
  EXPECT_EQ(initial.value.window_samples, 100);
  const auto set = rig.client.set_filter_config({.window_samples = 250,
                                                 .stable_band_mg = 0.2,
                                                 .stable_hold_ms = 300,
                                                 .telemetry_period_ms = 10});
  ASSERT_TRUE(set.ok()) << set.result.message;
  EXPECT_EQ(set.value.window_samples, 250);
  EXPECT_NEAR(set.value.stable_band_mg, 0.2, 1e-12);
  EXPECT_EQ(set.value.telemetry_period_ms, 10);
  EXPECT_EQ(rig.board.filter.stable_band_ug, 200);
  EXPECT_THROW(rig.client.set_filter_config({.telemetry_period_ms = 2}), std::invalid_argument);
  EXPECT_THROW(rig.client.set_filter_config({.window_samples = 0}), std::invalid_argument);
}

TEST(EndEffectorClient, RawSampleBatchArrivesWhole) {
  Rig rig;
  rig.client.connect();
  const auto batch = rig.client.request_raw_samples(5);
  ASSERT_TRUE(batch.ok()) << batch.result.message;
  ASSERT_EQ(batch.value.counts.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(batch.value.counts[i], -1000 * static_cast<int>(i));
  EXPECT_EQ(batch.value.interval_us, 1000);
  EXPECT_THROW(rig.client.request_raw_samples(0), std::invalid_argument);
  EXPECT_THROW(rig.client.request_raw_samples(2000), std::invalid_argument);
}

TEST(EndEffectorClient, FaultsAreReportedCountedAndCleared) {
  Rig rig;
  rig.client.connect();
  std::vector<FaultReport> seen;
  rig.client.on_fault([&](const FaultReport& f) { seen.push_back(f); });
  rig.board.send_emergency(p::ErrorCode::adc_fault, 0x42);
  rig.clock.sleep_for(10ms);
  const auto faults = rig.client.take_faults();
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_EQ(faults[0].code, p::ErrorCode::adc_fault);
  EXPECT_EQ(faults[0].detail, 0x42);
  EXPECT_NE(faults[0].describe().find("adc_fault"), std::string::npos);
  EXPECT_EQ(seen.size(), 1u);
  EXPECT_TRUE(rig.client.take_faults().empty());
  auto status = rig.client.fault_status();
  ASSERT_TRUE(status.ok());
  EXPECT_EQ(status.value.latched_faults, p::fault_bit(p::ErrorCode::adc_fault));
  EXPECT_EQ(status.value.heartbeat_timeouts, 2);
  ASSERT_TRUE(rig.client.clear_faults().ok());
  status = rig.client.fault_status();
  ASSERT_TRUE(status.ok());
  EXPECT_EQ(status.value.latched_faults, 0);
  EXPECT_THROW(rig.client.clear_faults(0), std::invalid_argument);
}

TEST(EndEffectorClient, BoardFailsSafeWhenTheHeartbeatStops) {
  Rig rig;
  rig.client.connect();
  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(200ms);
  ASSERT_EQ(rig.board.state, p::NodeState::operational);
  rig.client.stop_heartbeat();
  rig.clock.sleep_for(400ms);
  EXPECT_EQ(rig.board.state, p::NodeState::failsafe);
  const auto status = rig.client.board_status();
  ASSERT_TRUE(status);
  EXPECT_FALSE(status->actuators_enabled);
}

TEST(EndEffectorClient, BoardLostWhenItsHeartbeatStops) {
  Rig rig;
  rig.client.connect();
  rig.clock.sleep_for(150ms);
  EXPECT_TRUE(rig.client.board_alive());
  rig.board.silent = true;
  rig.clock.sleep_for(700ms);
  EXPECT_FALSE(rig.client.board_alive());
}

TEST(EndEffectorClient, TwoBoardsOnOneBusAreKeptApart) {
  VirtualClock clock;
  auto hub = can::InMemoryHub::create("mem:two");
  auto host_a = hub->endpoint();
  auto host_b = hub->endpoint();
  auto board1_bus = hub->endpoint();
  auto board2_bus = hub->endpoint();
  FakeBoard board1(clock, *board1_bus, 1);
  FakeBoard board2(clock, *board2_bus, 2);
  board1.mass_mg = 10.0;
  board2.mass_mg = 20.0;
  EndEffectorClient c1(clock, *host_a, 1);
  EndEffectorClient c2(clock, *host_b, 2);
  c1.connect();
  c2.connect();
  ASSERT_TRUE(c1.tare().ok());
  EXPECT_EQ(board1.commands.size(), 2u);  // identity request + tare
  EXPECT_EQ(board2.commands.size(), 1u);  // identity request only
  auto t1 = c1.wait_for_telemetry(100ms);
  auto t2 = c2.wait_for_telemetry(100ms);
  ASSERT_TRUE(t1 && t2);
  EXPECT_NEAR(t1->mass_mg, 10.0, 1e-9);
  EXPECT_NEAR(t2->mass_mg, 20.0, 1e-9);
  EXPECT_THROW(EndEffectorClient(clock, *host_a, 16), std::invalid_argument);
}

TEST(EndEffectorClient, SendFailureIsReported) {
  VirtualClock clock;
  // A bus that refuses every frame, as a bus-off controller does.
  struct RefusingBus final : can::CanBus {
    bool send(const p::CanFrame&) override { return false; }
    std::optional<p::CanFrame> receive() override { return std::nullopt; }
    can::BusStatus status() const override {
      can::BusStatus s;
      s.state = can::BusState::bus_off;
      return s;
    }
    std::string name() const override { return "refusing"; }
  } refusing;
  EndEffectorClient broken(clock, refusing, 1);
  const CommandResult r = broken.tare();
  EXPECT_EQ(r.status, CommandStatus::send_failed);
  EXPECT_NE(r.message.find("bus_off"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace granular::endeffector
