#include <gtest/gtest.h>

#include "granular/robot_sim/simulated_controller.hpp"

using namespace granular;
using namespace granular::egm;
using robot_sim::SimulatedController;

namespace {
const Endpoint kHost{"host", 1}, kRobot{"robot", 2};
struct Rig {
  VirtualClock clock;
  InMemoryNetwork net;
  std::unique_ptr<EgmTransport> host = net.endpoint(kHost), robot = net.endpoint(kRobot);
  std::vector<RobotStatus> drain() {
    std::vector<RobotStatus> out;
    while (auto d = host->receive()) out.push_back(*parse_robot(d->bytes));
    return out;
  }
  void reply(const motion::JointsDeg& q) {
    host->send(make_sensor(0, 0, q).SerializeAsString(), kRobot);
  }
};
}  // namespace

TEST(SimulatedController, SendsFeedbackEvery4ms) {
  Rig r;
  SimulatedController sim(r.clock, *r.robot, kHost);
  sim.start();
  r.clock.sleep_until(std::chrono::milliseconds(400));
  const auto p = r.drain();
  EXPECT_NEAR(static_cast<double>(p.size()), 100, 1);
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_EQ(p[k].seqno, k);
    EXPECT_TRUE(p[k].motors_on && p[k].mci_running && p[k].rapid_running);
  }
  EXPECT_EQ(p[1].tm_ms - p[0].tm_ms, 4U);
}

TEST(SimulatedController, FollowsWithLagUnderTheSpeedLimit) {
  Rig r;
  robot_sim::SimulatedControllerConfig cfg;
  SimulatedController sim(r.clock, *r.robot, kHost, cfg);
  motion::JointsDeg target = cfg.initial_joints_deg;
  target[0] = 30;
  double prev = sim.joints_deg()[0], vmax = 0;
  for (int k = 0; k < 500; ++k) {
    r.reply(target);
    sim.step(std::chrono::milliseconds(4 * k));
    vmax = std::max(vmax, (sim.joints_deg()[0] - prev) / 0.004);
    prev = sim.joints_deg()[0];
    if (k == 1) {
      EXPECT_LT(sim.joints_deg()[0], 1.0);  // lag: not there at once
    }
  }
  EXPECT_LE(vmax, cfg.limits.max_speed_deg_per_s[0] + 1e-9);
  EXPECT_GT(vmax, 0.9 * cfg.limits.max_speed_deg_per_s[0]);  // a 30 deg step saturates
  EXPECT_NEAR(sim.joints_deg()[0], 30, 1e-3);
}

TEST(SimulatedController, RefusesAReferenceOutsideTheJointLimits) {
  Rig r;
  SimulatedController sim(r.clock, *r.robot, kHost);
  sim.step(std::chrono::milliseconds(0));
  motion::JointsDeg bad{0, 0, 0, 0, 125, 0};
  r.reply(bad);
  sim.step(std::chrono::milliseconds(4));
  EXPECT_EQ(sim.mci_state(), SimulatedController::Mci::kError);
  EXPECT_NE(sim.last_error().find("joint 5"), std::string::npos);
  r.drain();
  // The session stays in error, the joints do not move, the error is reported.
  for (int k = 2; k < 50; ++k) {
    r.reply({10, 0, 0, 0, 60, 0});
    sim.step(std::chrono::milliseconds(4 * k));
  }
  EXPECT_NEAR(sim.joints_deg()[0], 0, 1e-12);
  const auto p = r.drain();
  ASSERT_FALSE(p.empty());
  EXPECT_TRUE(p.back().mci_error);
  sim.reset_error();
  sim.step(std::chrono::milliseconds(400));
  EXPECT_EQ(sim.mci_state(), SimulatedController::Mci::kRunning);
}

TEST(SimulatedController, CommTimeoutEndsAndRestartsTheSession) {
  Rig r;
  SimulatedController sim(r.clock, *r.robot, kHost);
  sim.start();
  r.clock.sleep_until(std::chrono::milliseconds(1100));  // no replies for > 1 s
  EXPECT_EQ(sim.comm_timeouts(), 1U);
  EXPECT_EQ(sim.sessions_started(), 2U);
  const auto p = r.drain();
  bool restarted = false;
  for (std::size_t k = 1; k < p.size(); ++k) restarted = restarted || p[k].seqno == 0;
  EXPECT_TRUE(restarted);
  robot_sim::SimulatedControllerConfig once;
  once.auto_restart = false;
  Rig r2;
  SimulatedController sim2(r2.clock, *r2.robot, kHost, once);
  sim2.start();
  r2.clock.sleep_until(std::chrono::milliseconds(1100));
  EXPECT_EQ(sim2.mci_state(), SimulatedController::Mci::kStopped);
  EXPECT_FALSE(r2.drain().back().mci_running);
}

TEST(SimulatedController, MotorsOffIgnoresReferencesAndRapidStoppedSendsNothing) {
  Rig r;
  SimulatedController sim(r.clock, *r.robot, kHost);
  sim.set_motors_on(false);
  for (int k = 0; k < 50; ++k) {
    r.reply({10, 0, 0, 0, 60, 0});
    sim.step(std::chrono::milliseconds(4 * k));
  }
  EXPECT_NEAR(sim.joints_deg()[0], 0, 1e-12);
  EXPECT_FALSE(r.drain().back().motors_on);
  sim.set_rapid_running(false);
  sim.step(std::chrono::milliseconds(400));
  EXPECT_TRUE(r.drain().empty());
}

// The shipped RAPID module's EGMRunJoint \CondTime: with the host holding the arm still,
// the session ends once every joint has been inside its band that long; the loop's next
// session follows after the gap, its seqnos from 0. Packets between say MCI stopped and
// converged.
TEST(SimulatedController, ASessionEndsAfterCondTimeConvergedAndTheLoopStartsTheNext) {
  Rig r;
  robot_sim::SimulatedControllerConfig cfg;
  cfg.cond_time = std::chrono::milliseconds(500);
  cfg.session_gap = std::chrono::milliseconds(20);
  SimulatedController sim(r.clock, *r.robot, kHost, cfg);
  std::vector<RobotStatus> seen;
  motion::JointsDeg target = cfg.initial_joints_deg;
  target[0] = 5;  // a short move first: not converged while it runs
  for (int k = 0; k < 400; ++k) {
    r.reply(target);
    sim.step(std::chrono::milliseconds(4 * k));
    for (auto& p : r.drain()) seen.push_back(p);
  }
  EXPECT_EQ(sim.sessions_converged(), 2U) << "1.6 s of holding: two sessions ended converged";
  EXPECT_EQ(sim.sessions_started(), 3U);
  std::size_t first_end = 0, restart = 0;
  for (std::size_t k = 1; k < seen.size(); ++k) {
    if (!first_end && seen[k - 1].mci_running && !seen[k].mci_running) first_end = k;
    if (first_end && !restart && seen[k].seqno == 0) restart = k;
  }
  ASSERT_GT(first_end, 0U);
  ASSERT_GT(restart, first_end);
  // The move took about 0.2 s; the session ended 0.5 s after convergence, not earlier.
  EXPECT_GT(first_end * 4, 600U);
  EXPECT_LT(first_end * 4, 900U);
  for (std::size_t k = first_end; k < restart; ++k) {
    EXPECT_FALSE(seen[k].mci_running);
    EXPECT_FALSE(seen[k].mci_error);
    EXPECT_TRUE(seen[k].convergence_met);
    EXPECT_TRUE(seen[k].motors_on && seen[k].rapid_running);
  }
  EXPECT_NEAR(static_cast<double>(restart - first_end) * 4, 20, 4.1) << "the gap";
  EXPECT_TRUE(seen[restart].mci_running);
  EXPECT_NEAR(sim.joints_deg()[0], 5, 0.1);
  EXPECT_EQ(sim.comm_timeouts(), 0U);

  // Without references from the host a session does not end by convergence: the comm
  // timeout ends it (the host never guided the arm).
  Rig quiet;
  SimulatedController alone(quiet.clock, *quiet.robot, kHost, cfg);
  alone.start();
  quiet.clock.sleep_until(std::chrono::milliseconds(900));
  EXPECT_EQ(alone.sessions_converged(), 0U);
  EXPECT_EQ(alone.sessions_started(), 1U);
}

// ERR_UDPUC_COMM and the ERROR handler's recovery: nothing is sent while it sets EGM up
// again, then a new session starts at seqno 0.
TEST(SimulatedController, ACommTimeoutIsFollowedBySilenceThenANewSession) {
  Rig r;
  robot_sim::SimulatedControllerConfig cfg;
  cfg.recovery_time = std::chrono::milliseconds(60);
  SimulatedController sim(r.clock, *r.robot, kHost, cfg);
  std::vector<std::pair<int, RobotStatus>> seen;  // (cycle, packet)
  for (int k = 0; k < 300; ++k) {
    if (k < 10) r.reply(cfg.initial_joints_deg);  // then the host pauses
    sim.step(std::chrono::milliseconds(4 * k));
    for (auto& p : r.drain()) seen.emplace_back(k, p);
  }
  EXPECT_EQ(sim.comm_timeouts(), 1U);
  EXPECT_EQ(sim.sessions_started(), 2U);
  std::size_t restart = 0;
  for (std::size_t k = 1; k < seen.size(); ++k)
    if (seen[k].second.seqno == 0) restart = k;
  ASSERT_GT(restart, 0U);
  const int silent_cycles = seen[restart].first - seen[restart - 1].first - 1;
  EXPECT_NEAR(silent_cycles * 4, 60, 8) << "no packets while the handler recovers";
  EXPECT_NE(sim.last_error().find("ERR_UDPUC_COMM"), std::string::npos);
}

// Motors off ends everything: the program stops, the controller reports it briefly and then
// sends nothing; motors on again does not restart EGM, starting the program does.
TEST(SimulatedController, MotorsOffEndsEverythingUntilTheProgramIsStartedAgain) {
  Rig r;
  SimulatedController sim(r.clock, *r.robot, kHost);
  int k = 0;
  auto run = [&](int cycles) {
    for (int n = 0; n < cycles; ++n, ++k) {
      r.reply({10, 0, 0, 0, 60, 0});
      sim.step(std::chrono::milliseconds(4 * k));
    }
  };
  run(50);
  ASSERT_TRUE(r.drain().back().mci_running);
  const double j1 = sim.joints_deg()[0];
  sim.set_motors_on(false);
  run(30);  // 120 ms: the report (100 ms) is over
  const auto report = r.drain();
  ASSERT_FALSE(report.empty());
  EXPECT_FALSE(report.back().motors_on);
  EXPECT_FALSE(report.back().mci_running);
  EXPECT_FALSE(report.back().rapid_running);
  EXPECT_FALSE(sim.rapid_running());
  run(50);  // past the report: quiet
  EXPECT_TRUE(r.drain().empty());
  sim.set_motors_on(true);
  run(50);
  EXPECT_TRUE(r.drain().empty()) << "EGM does not resume after motors off by itself";
  EXPECT_NEAR(sim.joints_deg()[0], j1, 0.5) << "the arm stopped where it was";
  sim.set_rapid_running(true);
  run(5);
  const auto again = r.drain();
  ASSERT_FALSE(again.empty());
  EXPECT_EQ(again.front().seqno, 0U);
  EXPECT_TRUE(again.back().mci_running && again.back().motors_on);
  EXPECT_EQ(sim.sessions_started(), 2U);
}

// Transport delay and jitter: a reference acts half the delay after it was sent, feedback
// arrives half the delay (plus up to the jitter) after it was measured, in order.
TEST(SimulatedController, TransportDelayAndJitterDelayBothDirectionsInOrder) {
  Rig r;
  robot_sim::SimulatedControllerConfig cfg;
  cfg.transport_delay = std::chrono::milliseconds(80);
  cfg.transport_jitter = std::chrono::milliseconds(12);
  SimulatedController sim(r.clock, *r.robot, kHost, cfg);
  motion::JointsDeg target = cfg.initial_joints_deg;
  target[0] = 10;
  std::vector<std::pair<int, RobotStatus>> seen;
  int moved_at = -1;
  for (int k = 0; k < 200; ++k) {
    r.reply(target);  // sent from cycle 0 on
    sim.step(std::chrono::milliseconds(4 * k));
    if (moved_at < 0 && sim.joints_deg()[0] > 1e-9) moved_at = k;
    for (auto& p : r.drain()) seen.emplace_back(k, p);
  }
  EXPECT_GE(moved_at * 4, 40) << "a reference acts 40 ms (half of 80) after it was sent";
  EXPECT_LE(moved_at * 4, 40 + 12 + 4);
  ASSERT_GT(seen.size(), 100U);
  double worst_late_ms = 0, least_late_ms = 1e9;
  for (std::size_t n = 0; n < seen.size(); ++n) {
    const double late_ms = seen[n].first * 4.0 - seen[n].second.tm_ms;
    worst_late_ms = std::max(worst_late_ms, late_ms);
    least_late_ms = std::min(least_late_ms, late_ms);
    if (n) {
      EXPECT_GT(seen[n].second.seqno, seen[n - 1].second.seqno) << "order is kept";
    }
  }
  EXPECT_GE(least_late_ms, 40);
  EXPECT_LE(worst_late_ms, 40 + 12 + 4);
  EXPECT_GT(worst_late_ms, least_late_ms) << "jitter";
  robot_sim::SimulatedControllerConfig bad;
  bad.transport_delay = std::chrono::milliseconds(500);
  EXPECT_THROW(SimulatedController(r.clock, *r.robot, kHost, bad), std::invalid_argument);
}

TEST(UdpRobotSimulator, StreamsOverUdp) {
  UdpTransport host("127.0.0.1", 0);
  robot_sim::UdpRobotSimulator sim({"127.0.0.1", 0}, host.local());
  std::atomic<bool> stop{false};
  sim.run(stop, std::chrono::milliseconds(60));
  int n = 0;
  while (auto d = host.receive()) n += parse_robot(d->bytes).has_value() ? 1 : 0;
  EXPECT_GE(n, 10);
}
