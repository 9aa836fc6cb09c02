// EGM faults between the host's EgmClient and the simulated IRB120 controller: 5 % packet
// loss in both directions over a dispense's worth of motions (each motion completes on its
// target or fails with a CellFault and the robot holds still), a robot that stops answering
// mid-motion (the host stops and reports within its feedback timeout), and garbage packets.
#include <gtest/gtest.h>

#include <random>

#include "granular/common/errors.hpp"
#include "granular/egm/client.hpp"
#include "granular/motion/trajectory.hpp"
#include "granular/robot_sim/simulated_controller.hpp"
#include "lossy_egm_transport.hpp"

using namespace granular;
using namespace std::chrono_literals;
using motion::JointsDeg;
using reliability::LossyEgmTransport;

namespace {

const egm::Endpoint kHost{"host", 6510}, kRobot{"robot", 6511};
const JointsDeg kHome{0, 0, 0, 0, 60, 0};

motion::JointTrajectory move(const JointsDeg& a, const JointsDeg& b) {
  return motion::TrajectoryPlanner(motion::Irb120(), motion::JointLimits{}, motion::ToolLimits{})
      .joint_move(a, b);
}

struct Link {
  explicit Link(double loss, std::uint64_t seed)
      : host_lossy(*host, loss, seed),
        robot_lossy(*robot, loss, seed + 1),
        sim(clock, robot_lossy, kHost),
        client(clock, host_lossy, {.robot = kRobot}) {
    sim.start();
  }
  VirtualClock clock;
  egm::InMemoryNetwork net;
  std::unique_ptr<egm::EgmTransport> host = net.endpoint(kHost), robot = net.endpoint(kRobot);
  LossyEgmTransport host_lossy, robot_lossy;
  robot_sim::SimulatedController sim;
  egm::EgmClient client;
};

}  // namespace

TEST(EgmFaults, FivePercentLossEveryMotionReachesItsTargetOrFailsSafely) {
  Link link(0.05, 11);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> joint(-25.0, 25.0);
  JointsDeg at = kHome;
  int completed = 0, failed = 0;
  for (int i = 0; i < 12; ++i) {  // about a dispense's number of primitives
    JointsDeg to = kHome;
    for (std::size_t j = 0; j < 6; ++j) to[j] += joint(rng);
    try {
      const auto r = link.client.execute(move(at, to));
      EXPECT_LE(r.final_error_deg, 0.05);
      EXPECT_LT(motion::max_joint_distance_deg(link.sim.joints_deg(), to), 0.06);
      at = to;
      ++completed;
    } catch (const CellFault& e) {
      ++failed;
      // Failing safely: the robot holds still where it is.
      const JointsDeg held = link.sim.joints_deg();
      link.clock.sleep_for(500ms);
      EXPECT_LT(motion::max_joint_distance_deg(link.sim.joints_deg(), held), 0.01) << e.what();
      at = link.client.read_feedback();
    }
  }
  EXPECT_GT(link.host_lossy.dropped + link.robot_lossy.dropped, 100u);
  EXPECT_GT(link.client.stats().lost, 0u);
  EXPECT_GE(completed, 10) << failed << " motions failed under 5 % loss";
}

TEST(EgmFaults, ARobotThatStopsAnsweringIsReportedWithinTheFeedbackTimeout) {
  Link link(0.0, 12);
  const auto t = move(kHome, {30, 20, -20, 40, 30, 50});
  // Stop the controller a quarter into the motion.
  const auto stop_at = link.clock.now() + std::chrono::duration_cast<Nanoseconds>(
                                              std::chrono::duration<double>(0.25 * t.duration_s()));
  const auto id = link.clock.schedule_periodic("stopper", 4ms, [&](Nanoseconds now) {
    if (now >= stop_at) link.sim.stop();
  });
  const auto start = link.clock.now();
  try {
    link.client.execute(t);
    FAIL() << "the motion completed without a robot";
  } catch (const CellFault& e) {
    const auto took = link.clock.now() - start;
    EXPECT_LT(took, stop_at - start + 200ms + 20ms) << "reported later than the feedback timeout";
    EXPECT_NE(std::string(e.what()).size(), 0u);
  }
  link.clock.cancel(id);
  const JointsDeg held = link.sim.joints_deg();
  link.clock.sleep_for(500ms);
  EXPECT_EQ(motion::max_joint_distance_deg(link.sim.joints_deg(), held), 0.0);
}

TEST(EgmFaults, GarbagePacketsAreCountedAndIgnored) {
  Link link(0.0, 13);
  std::mt19937_64 rng(9);
  for (int i = 0; i < 50; ++i) {
    std::string junk(static_cast<std::size_t>(rng() % 200), '\0');
    for (auto& c : junk) c = static_cast<char>(rng());
    link.host_lossy.inject(junk, kRobot);
  }
  const auto t = move(kHome, {10, 5, -5, 0, 50, 10});
  const auto r = link.client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GE(link.client.stats().bad_packets,
            40u);  // a few random strings may parse as empty messages
}
