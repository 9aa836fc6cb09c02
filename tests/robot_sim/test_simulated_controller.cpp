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

TEST(UdpRobotSimulator, StreamsOverUdp) {
  UdpTransport host("127.0.0.1", 0);
  robot_sim::UdpRobotSimulator sim({"127.0.0.1", 0}, host.local());
  std::atomic<bool> stop{false};
  sim.run(stop, std::chrono::milliseconds(60));
  int n = 0;
  while (auto d = host.receive()) n += parse_robot(d->bytes).has_value() ? 1 : 0;
  EXPECT_GE(n, 10);
}
