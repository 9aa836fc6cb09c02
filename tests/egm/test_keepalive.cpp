// The EGM keepalive between motions: with the controller's realistic 1 s comm timeout the
// session survives seconds of host waiting (in memory on a VirtualClock and over loopback
// UDP on a SteadyClock), the hold reference is the end of the last motion (no jump, one
// reply per packet), it stays quiet during a motion, and without it the session really ends.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "faulty_transport.hpp"
#include "granular/egm/client.hpp"
#include "granular/motion/trajectory.hpp"
#include "granular/robot_sim/simulated_controller.hpp"

using namespace granular;
using namespace granular::egm;
using namespace std::chrono_literals;
using motion::JointsDeg;

namespace {
const Endpoint kHost{"host", 6510}, kRobot{"robot", 6511};
const JointsDeg kStart{0, 0, 0, 0, 60, 0};
const JointsDeg kA{10, 5, -5, 0, 50, 10};
const JointsDeg kB{-5, 8, -2, 10, 55, -20};

motion::JointTrajectory move(const JointsDeg& a, const JointsDeg& b) {
  return motion::TrajectoryPlanner(motion::Irb120(), motion::JointLimits{}, motion::ToolLimits{})
      .joint_move(a, b);
}

std::vector<JointsDeg> references(const std::vector<std::string>& sent) {
  std::vector<JointsDeg> out;
  for (const auto& b : sent) {
    abb::egm::EgmSensor s;
    if (!s.ParseFromString(b)) continue;
    JointsDeg q{};
    for (int i = 0; i < 6; ++i) q[static_cast<std::size_t>(i)] = s.planned().joints().joints(i);
    out.push_back(q);
  }
  return out;
}

struct Link {
  Link() { sim.start(); }
  VirtualClock clock;
  InMemoryNetwork net;
  std::unique_ptr<EgmTransport> host_socket = net.endpoint(kHost), robot = net.endpoint(kRobot);
  test::RecordingTransport host{*host_socket};
  robot_sim::SimulatedController sim{clock, *robot, kHost};  // comm timeout 1 s
  EgmClient client{clock, host, {.robot = kRobot}};
};
}  // namespace

TEST(EgmKeepalive, SessionSurvivesLongWaitsBetweenMotionsHoldingTheLastTarget) {
  Link l;
  ASSERT_EQ(l.sim.sessions_started(), 0u);
  l.client.read_feedback();
  l.client.start_keepalive();
  l.client.execute(move(kStart, kA));
  const std::size_t sent_after_motion = l.host.sent.size();
  const auto cycles_before = l.sim.references_received();
  l.clock.sleep_for(5s);  // the host waits for the scale and the camera
  EXPECT_EQ(l.sim.comm_timeouts(), 0u) << l.sim.last_error();
  EXPECT_EQ(l.sim.sessions_started(), 1u);
  EXPECT_EQ(l.sim.mci_state(), robot_sim::SimulatedController::Mci::kRunning);
  EXPECT_LT(motion::max_joint_distance_deg(l.sim.joints_deg(), kA), 1e-6) << "held on the target";
  // One reply per robot cycle (5 s / 4 ms = 1250), never more.
  const auto held = l.sim.references_received() - cycles_before;
  EXPECT_GE(held, 1240u);
  EXPECT_LE(held, 1251u);
  EXPECT_EQ(l.client.stats().keepalive_replies, l.host.sent.size() - sent_after_motion);
  const auto refs = references(l.host.sent);
  for (std::size_t k = sent_after_motion; k < refs.size(); ++k)
    ASSERT_EQ(refs[k], kA) << "the hold reference is the last target, exactly";
  // The next motion continues the same session.
  l.client.execute(move(kA, kB));
  EXPECT_EQ(l.sim.sessions_started(), 1u);
  EXPECT_EQ(l.client.stats().sessions, 1u);
  EXPECT_LT(motion::max_joint_distance_deg(l.sim.joints_deg(), kB), 0.06);
}

TEST(EgmKeepalive, QuietDuringAMotionAndNoJumpAcrossTheWholeExchange) {
  Link l;
  l.client.read_feedback();
  l.client.start_keepalive();
  l.clock.sleep_for(300ms);
  const auto before = l.client.stats().keepalive_replies;
  EXPECT_GT(before, 60u);
  const auto t = move(kStart, kA);
  l.client.execute(t);
  EXPECT_EQ(l.client.stats().keepalive_replies, before)
      << "execute() owns the packets during a motion";
  l.clock.sleep_for(300ms);
  l.client.execute(move(kA, kStart));
  l.clock.sleep_for(300ms);
  const auto refs = references(l.host.sent);
  double worst = 0;
  for (std::size_t k = 1; k < refs.size(); ++k)
    worst = std::max(worst, motion::max_joint_distance_deg(refs[k], refs[k - 1]));
  EXPECT_LT(worst, 1.0) << "a jump between consecutive references";
  EXPECT_EQ(l.sim.comm_timeouts(), 0u);
}

TEST(EgmKeepalive, WithoutItTheRobotsSessionEndsAfterItsCommTimeout) {
  Link l;
  l.client.read_feedback();
  l.client.execute(move(kStart, kA));
  l.clock.sleep_for(2500ms);
  EXPECT_GE(l.sim.comm_timeouts(), 2u)
      << "the premise: a silent host loses the session every second";
  // Started late, the keepalive adopts the new session at the robot's own position.
  l.client.start_keepalive();
  l.clock.sleep_for(1500ms);
  const auto timeouts = l.sim.comm_timeouts();
  l.clock.sleep_for(2s);
  EXPECT_EQ(l.sim.comm_timeouts(), timeouts);
  EXPECT_GE(l.client.stats().sessions, 2u);
  EXPECT_LT(motion::max_joint_distance_deg(*l.client.hold_reference(), kA), 0.06);
  l.client.execute(move(*l.client.hold_reference(), kB));
  EXPECT_LT(motion::max_joint_distance_deg(l.sim.joints_deg(), kB), 0.06);
  l.client.stop_keepalive();
  EXPECT_FALSE(l.client.keepalive_running());
  EXPECT_THROW(l.client.start_keepalive(0ms), std::invalid_argument);
}

TEST(EgmKeepalive, OverLoopbackUdpOnASteadyClockTheSessionSurvivesThreeSeconds) {
  SteadyClock clock;
  UdpTransport host("127.0.0.1", 0);
  UdpTransport robot("127.0.0.1", 0);
  robot_sim::SimulatedController sim(clock, robot, host.local());  // comm timeout 1 s
  sim.start();
  EgmClient client(clock, host, {.robot = robot.local()});
  client.read_feedback();
  client.start_keepalive();
  client.execute(move(kStart, kA));
  clock.sleep_for(3s);
  EXPECT_EQ(sim.comm_timeouts(), 0u) << sim.last_error();
  EXPECT_EQ(sim.sessions_started(), 1u);
  EXPECT_GT(client.stats().keepalive_replies, 600u);  // about 750 robot cycles in 3 s
  client.execute(move(kA, kB));
  EXPECT_EQ(client.stats().sessions, 1u);
  EXPECT_LT(motion::max_joint_distance_deg(sim.joints_deg(), kB), 0.06);
}

TEST(EgmKeepalive, ThreadModeSurvivesAHostBusyForSecondsWithoutItsClock) {
  // The controller in real time on its own thread, as the rig's robot process.
  UdpTransport host("127.0.0.1", 0);
  robot_sim::UdpRobotSimulator sim({"127.0.0.1", 0}, host.local());  // comm timeout 1 s
  std::atomic<bool> stop{false};
  std::thread robot([&] { sim.run(stop); });
  SteadyClock clock;
  EgmClient client(clock, host, {.robot = sim.local()});
  client.read_feedback();
  client.start_keepalive(2ms, EgmClient::KeepaliveMode::thread);
  EXPECT_TRUE(client.keepalive_running());
  client.execute(move(kStart, kA));
  // The host computes for 2.5 s (a motion plan) without calling its clock: only the
  // keepalive thread answers the robot.
  SteadyClock elsewhere;
  elsewhere.sleep_for(2500ms);
  client.execute(move(kA, kB));
  const auto stats = client.stats();
  client.stop_keepalive();
  EXPECT_FALSE(client.keepalive_running());
  stop = true;
  robot.join();
  EXPECT_EQ(sim.controller().comm_timeouts(), 0u) << sim.controller().last_error();
  EXPECT_EQ(stats.sessions, 1u);
  EXPECT_GT(stats.keepalive_replies, 500u);  // about 625 robot cycles in 2.5 s
  EXPECT_LT(motion::max_joint_distance_deg(sim.controller().joints_deg(), kB), 0.06);
}
