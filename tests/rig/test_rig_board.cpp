// The rig across processes, seen from the host side of its CAN bus (label hil): the rig
// starts, its simulated board serves over the bus, the firmware's heartbeat failsafe trips
// when the host goes silent, and the rig stops leaving no process behind.
//
// The bus is $GRANULAR_RIG_TEST_CAN when set (the VM test runs this binary on
// socketcan:vcan0), else the user-space UDP bus.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

#include "granular/common/errors.hpp"
#include "granular/endeffector/end_effector_client.hpp"
#include "granular/protocol/codec.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using protocol::Ack;
using protocol::BoardHeartbeat;
using protocol::Emergency;
using protocol::ErrorCode;
using protocol::NodeState;
using protocol::Result;
using test::BusMonitor;
using test::wait_until;

constexpr std::uint8_t kNode = 1;

protocol::HostHeartbeat enabling_heartbeat(Nanoseconds now) {
  protocol::HostHeartbeat hb;
  hb.host_state = protocol::HostState::active;
  hb.actuators_enable = true;
  hb.uptime_ms = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now).count());
  return hb;
}

bool acked(BusMonitor& bus, protocol::MessageKind kind, std::uint8_t seq,
           Result* result = nullptr) {
  for (const auto& a : bus.all<Ack>()) {
    if (a.command == protocol::descriptor(kind).function_code && a.sequence == seq) {
      if (result != nullptr) *result = a.result;
      return true;
    }
  }
  return false;
}

TEST(Rig, StartsServesOverCanAndStopsCleanly) {
  Rig rig = Rig::start(test::test_settings("serves", false, false));
  const RigEndpoints e = rig.endpoints();
  ASSERT_EQ(e.pids.size(), 2U);
  EXPECT_TRUE(std::filesystem::exists(rig.dir() / "endpoints.yaml"));
  EXPECT_EQ(read_endpoints(rig.dir() / "endpoints.yaml").can_uri, e.can_uri);

  SteadyClock clock;
  BusMonitor bus(e.can_uri);
  // The board answers an IdentityRequest with Identity then Ack.
  protocol::IdentityRequest req;
  req.sequence = 0x2A;
  ASSERT_TRUE(bus.send(req, e.node_id));
  ASSERT_TRUE(wait_until(clock, 2000ms, [&] {
    return acked(bus, protocol::MessageKind::identity_request, 0x2A);
  })) << "no Ack for IdentityRequest";
  const auto ids = bus.all<protocol::Identity>();
  ASSERT_EQ(ids.size(), 1U);
  EXPECT_EQ(ids[0].sequence, 0x2A);
  EXPECT_EQ(ids[0].board_kind, protocol::BoardKind::simulated);
  EXPECT_EQ(ids[0].protocol_major, protocol::kProtocolVersionMajor);

  // Telemetry streams: consecutive sequence numbers, no ADC fault, the scale reads the
  // world's pan (the source container with its material), not a constant.
  bus.clear();
  ASSERT_TRUE(
      wait_until(clock, 2000ms, [&] { return bus.all<protocol::ScaleTelemetry>().size() >= 20; }));
  const auto tel = bus.all<protocol::ScaleTelemetry>();
  for (std::size_t i = 1; i < tel.size(); ++i) {
    EXPECT_EQ(static_cast<std::uint8_t>(tel[i].sequence - tel[i - 1].sequence), 1) << "frame " << i;
    EXPECT_FALSE(tel[i].adc_fault);
  }
  EXPECT_GE(bus.all<BoardHeartbeat>().size(), 1U);

  // Stop: every process exits 0 on SIGTERM and no member of their groups is left.
  const auto pids = e.pids;
  const auto statuses = rig.stop();
  for (const auto& [role, pid] : pids) {
    EXPECT_EQ(statuses.at(role), 0) << role << " did not stop cleanly";
    EXPECT_FALSE(process_group_alive(pid)) << role << " left a process behind";
  }
  EXPECT_FALSE(std::filesystem::exists(rig.dir() / "endpoints.yaml"));
}

TEST(Rig, TheHostsClientConnectsTaresAndDrivesTheMotor) {
  // The host's own EndEffectorClient on the rig's bus, exactly as on a real cell.
  Rig rig = Rig::start(test::test_settings("client", false, false));
  const RigEndpoints e = rig.endpoints();
  SteadyClock clock;
  auto bus = can::open_bus(e.can_uri);
  endeffector::EndEffectorClient client(clock, *bus, e.node_id);
  const auto id = client.connect();
  EXPECT_EQ(id.board_kind, protocol::BoardKind::simulated);
  EXPECT_EQ(id.protocol_major, protocol::kProtocolVersionMajor);

  // The board comes commissioned for its pan (zeroed with the empty source container on it):
  // the untared reading is the material in the source container.
  ASSERT_TRUE(wait_until(clock, 3000ms, [&] {
    auto t = client.latest_telemetry();
    return t && t->stable;
  }));
  const double gross_mg = client.latest_telemetry()->mass_mg;
  EXPECT_NEAR(gross_mg, e.initial_mass_mg, 2.0);
  // The board's status comes on its own period, not with every reading: wait for one (in a
  // loaded VM the first may come after the readings have settled).
  ASSERT_TRUE(wait_until(clock, 3000ms, [&] { return client.board_status().has_value(); }));
  const auto status = client.board_status();
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(status->calibrated);

  ASSERT_TRUE(client.tare().ok());
  ASSERT_TRUE(wait_until(clock, 3000ms, [&] {
    auto t = client.latest_telemetry();
    return t && t->tared && t->stable;
  }));
  EXPECT_NEAR(client.latest_telemetry()->mass_mg, 0.0, 1.0) << "net mass after tare";

  // Vibration: the board acks and the world's motor sees the duty.
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  client.set_actuators_enabled(true);
  ASSERT_TRUE(client.vibrate_continuous(0.4, 1500ms).ok());
  EXPECT_TRUE(
      wait_until(clock, 1000ms, [&] { return std::abs(link.vibration_duty() - 0.4) < 0.01; }))
      << "duty the world sees: " << link.vibration_duty();
  ASSERT_TRUE(client.stop_vibration().ok());
  EXPECT_TRUE(wait_until(clock, 1000ms, [&] { return link.vibration_duty() == 0.0; }));
  EXPECT_TRUE(client.board_alive());
  std::string faults;
  for (const auto& f : client.take_faults()) faults += f.describe() + "; ";
  EXPECT_TRUE(faults.empty()) << "faults reported: " << faults;
}

TEST(Rig, HeartbeatFailsafeTripsWhenTheHostGoesSilent) {
  Rig rig = Rig::start(test::test_settings("failsafe", false, false));
  const RigEndpoints e = rig.endpoints();
  SteadyClock clock;
  BusMonitor bus(e.can_uri);
  auto link = WorldLink::open(rig.dir() / "world.link", clock);

  // The host's heartbeat enables the actuators; continuous vibration with a long timeout.
  Nanoseconds last_heartbeat{0};
  const auto hb_id = clock.schedule_periodic("host.heartbeat", 100ms, [&](Nanoseconds now) {
    bus.send(enabling_heartbeat(now), e.node_id);
    last_heartbeat = now;
  });
  ASSERT_TRUE(wait_until(clock, 2000ms, [&] {
    const auto hbs = bus.all<BoardHeartbeat>();
    return !hbs.empty() && hbs.back().node_state == NodeState::operational;
  })) << "the board never became operational under the host's heartbeat";
  protocol::VibrateContinuous vib;
  vib.sequence = 7;
  vib.duty_pct = 40;      // continuous: at most the 50 % thermal budget
  vib.timeout_ms = 8000;  // the firmware allows at most 10 s
  ASSERT_TRUE(bus.send(vib, e.node_id));
  Result r = Result::internal_error;
  ASSERT_TRUE(wait_until(
      clock, 1000ms, [&] { return acked(bus, protocol::MessageKind::vibrate_continuous, 7, &r); }));
  ASSERT_EQ(r, Result::ok);
  // The motor really runs: the world sees the PWM duty over the physics link.
  ASSERT_TRUE(wait_until(clock, 1000ms, [&] { return link.vibration_duty() > 0.35; }))
      << "duty seen by the world: " << link.vibration_duty();

  // The host goes silent.
  bus.clear();
  clock.cancel(hb_id);
  const auto silent_at = last_heartbeat;
  ASSERT_TRUE(wait_until(clock, 2000ms, [&] {
    for (const auto& em : bus.all<Emergency>())
      if (em.error_code == ErrorCode::heartbeat_lost) return true;
    return false;
  })) << "no Emergency heartbeat_lost after the host went silent";
  const double tripped_after_ms =
      std::chrono::duration<double, std::milli>(clock.now() - silent_at).count();
  // Measured from the last heartbeat sent: the board's timeout, give or take delivery and
  // the rig's 1 ms loop (wide upper margin for a loaded machine or the VM).
  EXPECT_GE(tripped_after_ms, protocol::kHostHeartbeatTimeoutMs - 30.0);
  EXPECT_LE(tripped_after_ms, protocol::kHostHeartbeatTimeoutMs + 400.0);
  RecordProperty("failsafe_trip_ms", std::to_string(tripped_after_ms));
  std::printf("failsafe tripped %.1f ms after the last host heartbeat\n", tripped_after_ms);
  // The motor is off in the world, and the board says failsafe.
  EXPECT_TRUE(wait_until(clock, 500ms, [&] { return link.vibration_duty() == 0.0; }));
  ASSERT_TRUE(wait_until(clock, 1000ms, [&] {
    const auto hbs = bus.all<BoardHeartbeat>();
    return !hbs.empty() && hbs.back().node_state == NodeState::failsafe;
  }));
  const auto last = bus.all<BoardHeartbeat>().back();
  EXPECT_FALSE(last.vibrating);
  EXPECT_FALSE(last.actuators_enabled);
  EXPECT_NE(last.active_faults & protocol::fault_bit(ErrorCode::heartbeat_lost), 0);
}

TEST(Rig, NoProcessOutlivesAKilledOwner) {
  // A stand-in launcher process starts a rig and is SIGKILLed: its rig processes must go.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const auto settings = test::test_settings("orphans", false, false);
  const pid_t owner = fork();
  ASSERT_GE(owner, 0);
  if (owner == 0) {
    close(fds[0]);
    try {
      Rig rig = Rig::start(settings);
      pid_t pids[2] = {rig.endpoints().pids.at("world"), rig.endpoints().pids.at("mcu")};
      (void)!write(fds[1], pids, sizeof pids);
      pause();
    } catch (...) {
    }
    _exit(1);
  }
  close(fds[1]);
  pid_t pids[2] = {0, 0};
  ASSERT_EQ(read(fds[0], pids, sizeof pids), static_cast<ssize_t>(sizeof pids));
  close(fds[0]);
  EXPECT_TRUE(process_group_alive(pids[0]) && process_group_alive(pids[1]));
  kill(owner, SIGKILL);
  waitpid(owner, nullptr, 0);
  SteadyClock clock;
  EXPECT_TRUE(wait_until(clock, 3000ms, [&] {
    return !process_group_alive(pids[0]) && !process_group_alive(pids[1]);
  })) << "rig processes outlived their killed launcher";
}

TEST(Rig, AProcessThatCannotStartIsReportedWithItsLog) {
  auto s = test::test_settings("badstart", false, false);
  s.material = "no_such_material_preset";
  try {
    Rig rig = Rig::start(s);
    FAIL() << "a world with an unknown material started";
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("world"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no_such_material_preset"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace granular::rig
