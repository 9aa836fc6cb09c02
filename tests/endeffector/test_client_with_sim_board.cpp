// The client against the real firmware application on the simulated board
// (firmware/boards/sim), bridged to an in-memory bus on a VirtualClock, with the firmware's
// stand-in pan as the load cell.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/can/in_memory_bus.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"

namespace granular::endeffector {
namespace {

namespace p = protocol;
using namespace std::chrono_literals;

struct SimRig {
  VirtualClock clock;
  std::shared_ptr<can::InMemoryHub> hub = can::InMemoryHub::create("mem:sim");
  std::unique_ptr<can::InMemoryBus> host_bus = hub->endpoint();
  std::unique_ptr<can::InMemoryBus> board_bus = hub->endpoint();
  firmware::sim::PanModel pan{firmware::sim::PanModelConfig{}};
  firmware::sim::SimulatedBoard board{pan, 1, options()};
  Clock::ActivityId bridge;
  EndEffectorClient client{clock, *host_bus, 1};

  static firmware::sim::SimulatedBoardOptions options() {
    firmware::sim::SimulatedBoardOptions o;
    o.application.board_kind = p::BoardKind::simulated;  // the default is "unknown"
    return o;
  }

  SimRig() {
    bridge = clock.schedule_periodic("sim board", 1ms, [this](Nanoseconds now) {
      while (auto f = board_bus->receive()) board.deliver(*f);
      board.run_until(static_cast<std::uint64_t>(now.count() / 1000));
      p::CanFrame out;
      while (board.pop_transmit(out)) board_bus->send(out);
    });
  }
  ~SimRig() { clock.cancel(bridge); }
};

TEST(ClientWithSimulatedBoard, ConnectsAndChecksTheVersion) {
  SimRig rig;
  rig.clock.sleep_for(50ms);  // boot
  const BoardIdentity id = rig.client.connect();
  EXPECT_EQ(id.protocol_major, p::kProtocolVersionMajor);
  EXPECT_EQ(id.board_kind, p::BoardKind::simulated);
  rig.clock.sleep_for(300ms);
  EXPECT_TRUE(rig.client.board_alive());
  auto status = rig.client.board_status();
  ASSERT_TRUE(status);
  EXPECT_FALSE(status->actuators_enabled);
}

TEST(ClientWithSimulatedBoard, ZeroTareAndAStableReading) {
  SimRig rig;
  rig.clock.sleep_for(50ms);
  rig.client.connect();
  ASSERT_TRUE(rig.client.wait_for_stable(5s)) << "the empty pan never read stable";
  const CommandResult zeroed = rig.client.zero();
  ASSERT_TRUE(zeroed.ok()) << zeroed.message;
  auto empty = rig.client.wait_for_stable(5s);
  ASSERT_TRUE(empty);
  EXPECT_NEAR(empty->mass_mg, 0.0, 0.2);
  rig.pan.set_load_mg(150.0);
  rig.clock.sleep_for(100ms);
  auto loaded = rig.client.wait_for_stable(10s);
  ASSERT_TRUE(loaded) << "never stable with 150 mg";
  EXPECT_NEAR(loaded->mass_mg, 150.0, 0.5);
  auto settled = rig.client.latest_settled();
  ASSERT_TRUE(settled);
  EXPECT_TRUE(settled->valid);
  EXPECT_NEAR(settled->settled_mass_mg, 150.0, 1.0);
  const CommandResult tared = rig.client.tare();
  ASSERT_TRUE(tared.ok()) << tared.message;
  rig.clock.sleep_for(100ms);
  auto net = rig.client.wait_for_stable(5s);
  ASSERT_TRUE(net);
  EXPECT_NEAR(net->mass_mg, 0.0, 0.2);
  EXPECT_TRUE(net->tared);
}

TEST(ClientWithSimulatedBoard, VibrationNeedsTheHeartbeatAndFailsSafeWithoutIt) {
  SimRig rig;
  rig.clock.sleep_for(50ms);
  rig.client.connect();
  const CommandResult refused = rig.client.vibrate_continuous(0.5, 200ms);
  EXPECT_EQ(refused.status, CommandStatus::rejected) << refused.message;
  EXPECT_EQ(refused.board_result, p::Result::actuators_disabled) << refused.message;
  EXPECT_EQ(rig.board.pwm_duty(), 0.0F);

  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(150ms);
  const CommandResult started = rig.client.vibrate_continuous(0.5, 200ms);
  ASSERT_TRUE(started.ok()) << started.message;
  rig.clock.sleep_for(50ms);
  EXPECT_NEAR(rig.board.pwm_duty(), 0.5F, 0.02F);
  ASSERT_TRUE(rig.client.stop_vibration().ok());
  rig.clock.sleep_for(5ms);
  EXPECT_EQ(rig.board.pwm_duty(), 0.0F);

  rig.clock.sleep_for(1s);  // let the firmware's thermal window (max 50 % over 1 s) empty
  const CommandResult again = rig.client.vibrate_continuous(0.4, 5s);
  ASSERT_TRUE(again.ok()) << again.message;
  rig.clock.sleep_for(50ms);
  EXPECT_GT(rig.board.pwm_duty(), 0.0F);
  rig.client.stop_heartbeat();  // the host goes silent
  rig.clock.sleep_for(400ms);
  EXPECT_EQ(rig.board.pwm_duty(), 0.0F) << "failsafe must stop the motor";
  bool heartbeat_lost = false;
  for (const FaultReport& f : rig.client.take_faults())
    heartbeat_lost = heartbeat_lost || f.code == p::ErrorCode::heartbeat_lost;
  EXPECT_TRUE(heartbeat_lost) << "no heartbeat_lost emergency frame";
}

TEST(ClientWithSimulatedBoard, PulseTrainRunsForItsDuration) {
  SimRig rig;
  rig.clock.sleep_for(50ms);
  rig.client.connect();
  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(150ms);
  const CommandResult r = rig.client.vibrate_pulse_train(
      {.duty_0_1 = 0.6, .on_time_ms = 20.0, .off_time_ms = 30.0, .count = 4});
  ASSERT_TRUE(r.ok()) << r.message;
  // Sample the duty every millisecond over the train (4 x 50 ms) and a little after.
  int on_ms = 0;
  for (int t = 0; t < 260; ++t) {
    rig.clock.sleep_for(1ms);
    if (rig.board.pwm_duty() > 0.0F) ++on_ms;
  }
  EXPECT_NEAR(on_ms, 80, 6) << "4 pulses of 20 ms";
  EXPECT_EQ(rig.board.pwm_duty(), 0.0F);
}

TEST(ClientWithSimulatedBoard, FilterConfigRawSamplesAndFaultStatus) {
  SimRig rig;
  rig.clock.sleep_for(50ms);
  rig.client.connect();
  const auto filter = rig.client.get_filter_config();
  ASSERT_TRUE(filter.ok()) << filter.result.message;
  FilterSettings wanted = filter.value;
  wanted.telemetry_period_ms = 50;
  const auto set = rig.client.set_filter_config(wanted);
  ASSERT_TRUE(set.ok()) << set.result.message;
  EXPECT_EQ(set.value.telemetry_period_ms, 50);

  const auto batch = rig.client.request_raw_samples(9);
  ASSERT_TRUE(batch.ok()) << batch.result.message;
  ASSERT_EQ(batch.value.counts.size(), 9u);
  for (std::int32_t c : batch.value.counts) EXPECT_NEAR(c, 12000, 50) << "empty pan offset";

  const auto faults = rig.client.fault_status();
  ASSERT_TRUE(faults.ok()) << faults.result.message;
}

}  // namespace
}  // namespace granular::endeffector
