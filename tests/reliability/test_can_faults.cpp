// CAN faults between the host's EndEffectorClient and the real firmware application on the
// simulated board: dropped, truncated (malformed), duplicated and delayed frames, a bus-off,
// and a silent host. Every command must end in a typed result (ok, or a timeout / refusal
// the supervisor turns into a CellFault); nothing may crash, hang or act twice; the motor
// must stop when the host goes silent.
#include <gtest/gtest.h>

#include "granular/can/in_memory_bus.hpp"
#include "granular/common/errors.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/firmware/sim/pan_model.hpp"
#include "granular/firmware/sim/simulated_board.hpp"
#include "granular/rig/faulty_can_bus.hpp"

namespace {

namespace p = granular::protocol;
using namespace std::chrono_literals;
using granular::Nanoseconds;
using granular::endeffector::CommandStatus;
using granular::rig::FaultyCanBus;

struct Rig {
  explicit Rig(std::uint64_t seed) : faulty(*host_bus, clock, seed) {
    bridge = clock.schedule_periodic("board", 1ms, [this](Nanoseconds now) {
      while (auto f = board_bus->receive()) board.deliver(*f);
      board.run_until(static_cast<std::uint64_t>(now.count() / 1000));
      p::CanFrame out;
      while (board.pop_transmit(out)) board_bus->send(out);
    });
  }
  ~Rig() { clock.cancel(bridge); }
  static granular::firmware::sim::SimulatedBoardOptions options() {
    granular::firmware::sim::SimulatedBoardOptions o;
    o.application.board_kind = p::BoardKind::simulated;
    return o;
  }
  /// connect() with retries: a lost identity frame is a timeout, the caller may retry.
  void connect() {
    clock.sleep_for(50ms);
    for (int attempt = 0;; ++attempt) {
      try {
        client.connect();
        return;
      } catch (const granular::CellFault&) {
        if (attempt == 4) throw;
      }
    }
  }

  granular::VirtualClock clock;
  std::shared_ptr<granular::can::InMemoryHub> hub = granular::can::InMemoryHub::create("mem:rel");
  std::unique_ptr<granular::can::InMemoryBus> host_bus = hub->endpoint();
  std::unique_ptr<granular::can::InMemoryBus> board_bus = hub->endpoint();
  granular::firmware::sim::PanModel pan{granular::firmware::sim::PanModelConfig{}};
  granular::firmware::sim::SimulatedBoard board{pan, 1, options()};
  FaultyCanBus faulty;
  granular::endeffector::EndEffectorClient client{clock, faulty, 1};
  granular::Clock::ActivityId bridge;
};

struct Tally {
  int ok = 0, timeout = 0, other = 0;
  void add(const granular::endeffector::CommandResult& r) {
    if (r.ok())
      ++ok;
    else if (r.status == CommandStatus::timeout)
      ++timeout;
    else
      ++other;
  }
};

/// 60 filter-config round trips and stable readings under the rig's faults.
Tally exercise(Rig& rig) {
  Tally t;
  for (int i = 0; i < 60; ++i) {
    auto r = rig.client.get_filter_config();
    t.add(r.result);
    if (r.ok()) {
      EXPECT_EQ(r.value.telemetry_period_ms, 10) << "a reply decoded wrongly";
    }
  }
  return t;
}

}  // namespace

TEST(CanFaults, FivePercentDroppedFramesEveryCommandEndsTypedAndMostSucceed) {
  Rig rig(1);
  rig.faulty.faults.drop = 0.05;
  rig.connect();
  const Tally t = exercise(rig);
  EXPECT_EQ(t.other, 0);
  EXPECT_GE(t.ok, 48) << "timeouts " << t.timeout;  // each round trip is lost with p ~ 0.1
  EXPECT_GT(rig.faulty.dropped, 0u);
  EXPECT_GT(rig.client.telemetry_frames_lost(), 0u) << "lost telemetry is counted from gaps";
  EXPECT_TRUE(rig.client.board_alive()) << "heartbeats every 100 ms survive 5 % loss";
  rig.pan.set_load_mg(120.0);
  auto reading = rig.client.wait_for_stable(10s);
  ASSERT_TRUE(reading);
  EXPECT_NEAR(reading->mass_mg, 120.0, 1.0);
}

TEST(CanFaults, TruncatedFramesAreCountedAsMalformedOnBothSides) {
  Rig rig(2);
  rig.connect();
  rig.faulty.faults.truncate = 0.05;
  const Tally t = exercise(rig);
  EXPECT_EQ(t.other + t.ok + t.timeout, 60);
  EXPECT_GE(t.ok, 40);
  EXPECT_GT(rig.faulty.truncated, 0u);
  EXPECT_GT(rig.client.malformed_frames(), 0u) << "the host counts what it cannot decode";
  EXPECT_GT(rig.board.application().faults().can_malformed, 0u) << "the firmware counts them too";
  rig.faulty.faults.truncate = 0;
  EXPECT_TRUE(rig.client.get_filter_config().ok()) << "the link recovers once frames are whole";
}

TEST(CanFaults, DuplicatedFramesDoNotConfuseCommandsOrActTwice) {
  Rig rig(3);
  rig.connect();
  rig.faulty.faults.duplicate = 0.3;
  const Tally t = exercise(rig);
  EXPECT_EQ(t.ok, 60) << "timeouts " << t.timeout << " other " << t.other;
  // A duplicated pulse-train command must not lengthen the train (4 x 20 ms on).
  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(150ms);
  rig.faulty.faults.duplicate = 1.0;
  ASSERT_TRUE(rig.client
                  .vibrate_pulse_train(
                      {.duty_0_1 = 0.6, .on_time_ms = 20.0, .off_time_ms = 30.0, .count = 4})
                  .ok());
  int on_ms = 0;
  for (int i = 0; i < 400; ++i) {
    rig.clock.sleep_for(1ms);
    if (rig.board.pwm_duty() > 0.0F) ++on_ms;
  }
  EXPECT_LE(on_ms, 86) << "the duplicate restarted or extended the train";
  EXPECT_GE(on_ms, 60);
}

TEST(CanFaults, DelayedFramesWithinTheAckTimeoutStillSucceedLongerOnesTimeOutCleanly) {
  Rig rig(4);
  rig.connect();
  rig.faulty.faults.delay_min = 5ms;
  rig.faulty.faults.delay_max = 60ms;
  Tally t = exercise(rig);
  EXPECT_EQ(t.ok, 60) << "delays of 5-60 ms are within the 250 ms ack timeout";
  rig.faulty.faults.delay_min = 400ms;
  rig.faulty.faults.delay_max = 450ms;
  const auto late = rig.client.get_filter_config();
  EXPECT_EQ(late.result.status, CommandStatus::timeout) << late.result.message;
  rig.faulty.faults.delay_min = rig.faulty.faults.delay_max = 0ms;
  rig.clock.sleep_for(600ms);  // the late ack arrives now and must be ignored
  const auto after = rig.client.get_filter_config();
  EXPECT_TRUE(after.ok()) << after.result.message;
}

TEST(CanFaults, HostBusOffFailsCommandsAtOnceAndRecovers) {
  Rig rig(5);
  rig.connect();
  rig.faulty.faults.bus_off = true;
  const auto start = rig.clock.now();
  const auto r = rig.client.tare();
  EXPECT_EQ(r.status, CommandStatus::send_failed) << r.message;
  EXPECT_LT(rig.clock.now() - start, 50ms)
      << "a refused send is reported at once, not after a timeout";
  rig.faulty.faults.bus_off = false;
  rig.clock.sleep_for(200ms);
  EXPECT_TRUE(rig.client.get_filter_config().ok());
}

TEST(CanFaults, BoardBusOffIsSurvivedTheBoardRecoversAndAnswersAgain) {
  Rig rig(6);
  rig.connect();
  rig.board.force_bus_off();
  rig.clock.sleep_for(50ms);
  rig.clock.sleep_for(500ms);
  EXPECT_FALSE(rig.board.bus_off()) << "the firmware asks for recovery";
  const auto r = rig.client.get_filter_config();
  EXPECT_TRUE(r.ok()) << r.result.message;
}

TEST(CanFaults, SilentHostTheFirmwareFailsafeStopsTheMotorWithinItsTimeout) {
  Rig rig(7);
  rig.connect();
  rig.client.set_actuators_enabled(true);
  rig.clock.sleep_for(150ms);
  ASSERT_TRUE(rig.client.vibrate_continuous(0.5, 10s).ok());
  rig.clock.sleep_for(20ms);
  ASSERT_GT(rig.board.pwm_duty(), 0.0F);
  rig.faulty.faults.silent = true;  // the host hangs: nothing it sends reaches the bus
  const auto silent_from = rig.clock.now();
  // The last heartbeat may have gone out just before; the timeout is 200 ms.
  Nanoseconds stopped_after{-1};
  for (int ms = 0; ms < 600; ++ms) {
    rig.clock.sleep_for(1ms);
    if (rig.board.pwm_duty() == 0.0F) {
      stopped_after = rig.clock.now() - silent_from;
      break;
    }
  }
  ASSERT_GE(stopped_after.count(), 0) << "the motor kept running";
  EXPECT_LE(stopped_after, 200ms + 5ms) << "failsafe after the 200 ms host-heartbeat timeout";
  EXPECT_GE(stopped_after, 100ms) << "stopped before the timeout: not the failsafe";
  bool lost = false;
  for (const auto& f : rig.client.take_faults())
    lost = lost || f.code == p::ErrorCode::heartbeat_lost;
  EXPECT_TRUE(lost) << "the board reports heartbeat_lost";
}
