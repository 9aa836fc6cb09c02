// The EGM client against the simulated controller (a scripted, deterministic robot peer):
// in memory on a VirtualClock and over loopback UDP, with loss, duplication, reordering, a
// stopped robot, motors off, an EGM error, foreign senders, and recorded packets.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "faulty_transport.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/client.hpp"
#include "granular/motion/trajectory.hpp"
#include "granular/robot_sim/simulated_controller.hpp"

using namespace granular;
using namespace granular::egm;
using motion::JointsDeg;

namespace {
const Endpoint kHost{"host", 6510}, kRobot{"robot", 6511};
const JointsDeg kStart{0, 0, 0, 0, 60, 0};

motion::JointTrajectory move(const JointsDeg& a, const JointsDeg& b) {
  motion::JointLimits careful;
  careful.max_speed_deg_per_s = {40, 40, 40, 60, 60, 80};
  careful.max_accel_deg_per_s2 = {50, 50, 50, 64, 64, 84};
  careful.max_jerk_deg_per_s3 = {400, 400, 400, 600, 600, 800};
  return motion::TrajectoryPlanner(motion::Irb120(), careful, motion::ToolLimits{})
      .joint_move(a, b);
}

double max_step(const std::vector<std::string>& sent) {
  double worst = 0;
  std::optional<JointsDeg> prev;
  for (const auto& b : sent) {
    abb::egm::EgmSensor s;
    if (!s.ParseFromString(b)) continue;
    JointsDeg q{};
    for (int i = 0; i < 6; ++i) q[static_cast<std::size_t>(i)] = s.planned().joints().joints(i);
    if (prev) worst = std::max(worst, motion::max_joint_distance_deg(q, *prev));
    prev = q;
  }
  return worst;
}

struct Cell {
  VirtualClock clock;
  InMemoryNetwork net;
  std::unique_ptr<EgmTransport> host = net.endpoint(kHost), robot = net.endpoint(kRobot);
};
}  // namespace

TEST(EgmClient, FollowsATrajectoryInMemory) {
  Cell c;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost);
  sim.start();
  test::RecordingTransport rec(*c.host);
  EgmClient client(c.clock, rec, {.robot = kRobot});
  const auto t = move(kStart, {10, -5, 8, 0, 50, 20});
  const ExecuteResult r = client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_LT(motion::max_joint_distance_deg(sim.joints_deg(), t.back()), 0.05);
  EXPECT_GE(r.references_sent, t.size());
  // Robot-paced: one reply per robot packet, every 4 ms of virtual time.
  EXPECT_NEAR(std::chrono::duration<double>(r.elapsed).count(),
              0.004 * static_cast<double>(r.references_sent), 0.02);
  EXPECT_EQ(client.stats().replies, rec.sent.size());
  // The first reply of the session is the robot's feedback; seqnos count from 0.
  abb::egm::EgmSensor first;
  ASSERT_TRUE(first.ParseFromString(rec.sent.front()));
  EXPECT_EQ(first.header().seqno(), 0U);
  EXPECT_EQ(first.planned().joints().joints(4), kStart[4]);
  // A second motion continues from where the first ended.
  EXPECT_NO_THROW(client.execute(move(t.back(), kStart)));
}

TEST(EgmClient, LossDuplicationAndReorderingNeverMakeAJump) {
  Cell c;
  test::FaultyTransport lossy(*c.robot, 7, 5, 11);  // the robot's packets to the host
  robot_sim::SimulatedController sim(c.clock, lossy, kHost);
  sim.start();
  test::RecordingTransport rec(*c.host);
  EgmClient client(c.clock, rec, {.robot = kRobot});
  const auto t = move(kStart, {20, 10, -10, 30, 40, -30});
  double traj_step = 0;
  for (std::size_t k = 1; k < t.size(); ++k)
    traj_step =
        std::max(traj_step, motion::max_joint_distance_deg(t.samples()[k], t.samples()[k - 1]));
  const ExecuteResult r = client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GT(client.stats().duplicates, 0U);
  EXPECT_GT(client.stats().stale, 0U);
  EXPECT_GT(client.stats().lost, 0U);
  EXPECT_LE(max_step(rec.sent), traj_step + 1e-9);  // never more than one sample ahead
}

TEST(EgmClient, AStoppedRobotFailsTheMotion) {
  Cell c;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost);
  sim.start();
  EgmClientConfig cfg{.robot = kRobot};
  cfg.feedback_timeout = std::chrono::milliseconds(100);
  EgmClient client(c.clock, *c.host, cfg);
  // The robot stops sending half-way (RAPID stopped).
  c.clock.schedule_periodic(
      "stop robot", std::chrono::seconds(10), [&](Nanoseconds) { sim.set_rapid_running(false); },
      std::chrono::milliseconds(300));
  const Nanoseconds t0 = c.clock.now();
  try {
    client.execute(move(kStart, {40, 0, 0, 0, 60, 0}));
    FAIL() << "no error";
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("feedback stopped"), std::string::npos) << e.what();
  }
  EXPECT_LT(c.clock.now() - t0, std::chrono::milliseconds(500));
  // With no robot at all the start times out (does not wait for ever).
  Cell quiet;
  EgmClient lonely(quiet.clock, *quiet.host, {.robot = kRobot});
  EXPECT_THROW(lonely.execute(move(kStart, kStart)), CellFault);
}

TEST(EgmClient, MotorsOffAndEgmErrorsAreErrors) {
  Cell c;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost);
  sim.start();
  EgmClient client(c.clock, *c.host, {.robot = kRobot});
  sim.set_motors_on(false);
  try {
    client.execute(move(kStart, {5, 0, 0, 0, 60, 0}));
    FAIL();
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("motors are off"), std::string::npos);
  }
  sim.set_motors_on(true);
  // A reference outside the controller's limits: the controller ends the session with an
  // error and the client reports it.
  Cell d;
  robot_sim::SimulatedControllerConfig narrow;
  narrow.limits.max_deg[0] = 5;
  robot_sim::SimulatedController strict(d.clock, *d.robot, kHost, narrow);
  strict.start();
  EgmClient c2(d.clock, *d.host, {.robot = kRobot});
  try {
    c2.execute(move(kStart, {10, 0, 0, 0, 60, 0}));
    FAIL();
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("EGM error"), std::string::npos) << e.what();
  }
  EXPECT_EQ(strict.mci_state(), robot_sim::SimulatedController::Mci::kError);
  EXPECT_NE(strict.last_error().find("joint 1"), std::string::npos);
}

TEST(EgmClient, RefusesReferencesFarFromTheFeedbackAndWrongStarts) {
  Cell c;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost);
  sim.start();
  EgmClientConfig cfg{.robot = kRobot};
  cfg.max_reference_deviation_deg = 0.2;  // tighter than the servo lag of a real move
  EgmClient client(c.clock, *c.host, cfg);
  try {
    client.execute(move(kStart, {30, 0, 0, 0, 60, 0}));
    FAIL();
  } catch (const CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("refused"), std::string::npos) << e.what();
  }
  EgmClient c2(c.clock, *c.host, {.robot = kRobot});
  const JointsDeg here = c2.read_feedback();
  JointsDeg elsewhere = here;
  elsewhere[0] += 5;
  EXPECT_THROW(c2.execute(move(elsewhere, here)), CellFault);
}

TEST(EgmClient, IgnoresAndCountsPacketsFromUnexpectedAddresses) {
  Cell c;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost);
  sim.start();
  auto intruder = c.net.endpoint({"intruder", 9999});
  robot_sim::SimulatedControllerConfig wrong;
  wrong.initial_joints_deg = {50, 0, 0, 0, 60, 0};
  robot_sim::SimulatedController fake(c.clock, *intruder, kHost, wrong);
  fake.start();
  EgmClient client(c.clock, *c.host, {.robot = kRobot});
  const auto r = client.execute(move(kStart, {10, 0, 0, 0, 60, 0}));
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GT(client.stats().foreign_packets, 100U);
}

TEST(EgmClient, RecordedPacketsDriveTheProtocol) {
  // A recorded robot session fed straight into the host's endpoint; the replies are checked.
  VirtualClock clock;
  InMemoryNetwork net;
  auto host = net.endpoint(kHost);
  auto robot = net.endpoint(kRobot);
  std::vector<std::string> recording;
  for (std::uint32_t k = 0; k < 400; ++k) {
    RobotMessage m;
    m.seqno = k;
    m.tm_ms = 4 * k;
    m.joints_deg = kStart;
    recording.push_back(make_robot(m).SerializeAsString());
  }
  std::size_t played = 0;
  clock.schedule_periodic("replay", std::chrono::milliseconds(4), [&](Nanoseconds) {
    if (played < recording.size()) robot->send(recording[played++], kHost);
  });
  EgmClientConfig cfg{.robot = kRobot};
  cfg.settle_timeout = std::chrono::milliseconds(200);
  EgmClient client(clock, *host, cfg);
  const auto t = move(kStart, {0.5, 0, 0, 0, 60, 0});
  // The "robot" never moves: the motion must fail to converge, after streaming all samples.
  EXPECT_THROW(client.execute(t), CellFault);
  std::vector<JointsDeg> replies;
  while (auto d = robot->receive()) {
    abb::egm::EgmSensor s;
    ASSERT_TRUE(s.ParseFromString(d->bytes));
    EXPECT_EQ(s.header().seqno(), replies.size());
    JointsDeg q{};
    for (int i = 0; i < 6; ++i) q[static_cast<std::size_t>(i)] = s.planned().joints().joints(i);
    replies.push_back(q);
  }
  ASSERT_GT(replies.size(), t.size());
  EXPECT_EQ(replies[0], kStart);  // session start: the robot's own feedback
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_EQ(replies[k], t.samples()[k]);
}

TEST(EgmClient, OverLoopbackUdpWithLoss) {
  SteadyClock clock;
  UdpTransport host("127.0.0.1", 0);
  UdpTransport robot_socket("127.0.0.1", 0);
  test::FaultyTransport robot(robot_socket, 9, 13, 17);
  robot_sim::SimulatedController sim(clock, robot, host.local());
  sim.start();
  EgmClient client(clock, host, {.robot = robot_socket.local()});
  const auto t = move(kStart, {3, 2, -2, 0, 58, 5});
  const auto r = client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GT(client.stats().lost, 0U);
  EXPECT_LT(motion::max_joint_distance_deg(sim.joints_deg(), t.back()), 0.06);
}

namespace {
/// A move, a still hold of `hold_s` (constant references), and a move back.
// A scripted robot's packet: seqno, the clock's time and the arm at kStart.
RobotMessage still_at_start(std::uint32_t seqno, Nanoseconds now) {
  RobotMessage m;
  m.seqno = seqno;
  m.tm_ms = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now).count());
  m.joints_deg = kStart;
  return m;
}

// What a motion's CellFault says ("" when the motion ends without one).
std::string fault_of(EgmClient& client, const motion::JointTrajectory& t) {
  try {
    client.execute(t);
  } catch (const CellFault& e) {
    return e.what();
  }
  return "";
}

motion::JointTrajectory move_hold_move(const JointsDeg& a, const JointsDeg& b, double hold_s) {
  motion::JointTrajectory t = move(a, b);
  std::vector<JointsDeg> still(static_cast<std::size_t>(hold_s / 0.004) + 1, b);
  t.append(motion::JointTrajectory(motion::kEgmPeriod, still));
  t.append(move(b, a));
  return t;
}
}  // namespace

// The shipped RAPID module ends a session when the arm has been converged for \CondTime and
// loops to the next: the client waits through the gap, answers the new session's first
// packet with the feedback and goes on with the motion, in a motion and between motions.
TEST(EgmClient, RidesThroughSessionsThatEndByConvergence) {
  Cell c;
  robot_sim::SimulatedControllerConfig cfg;
  cfg.cond_time = std::chrono::milliseconds(300);
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost, cfg);
  sim.start();
  test::RecordingTransport rec(*c.host);
  EgmClient client(c.clock, rec, {.robot = kRobot});
  const JointsDeg there{10, -5, 8, 0, 50, 20};
  const auto t = move_hold_move(kStart, there, 1.0);
  const ExecuteResult r = client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GE(sim.sessions_converged(), 2U) << "1 s held still with a 0.3 s CondTime";
  EXPECT_EQ(client.stats().sessions_resumed, sim.sessions_converged());
  EXPECT_GT(client.stats().between_sessions, 0U);
  EXPECT_EQ(sim.comm_timeouts(), 0U);
  EXPECT_LE(max_step(rec.sent), 1.0) << "no jump across a session restart";
  // Between motions: the keepalive holds through several session ends, the next motion runs.
  client.start_keepalive();
  c.clock.sleep_for(std::chrono::seconds(2));
  const std::uint64_t ended = sim.sessions_converged();
  EXPECT_GE(ended, 4U);
  EXPECT_NO_THROW(client.execute(move(kStart, there)));
  EXPECT_LT(motion::max_joint_distance_deg(sim.joints_deg(), there), 0.05);
  // A restart in a motion after a session that did not end converged is still a fault: the
  // controller timed out while the arm was moving.
  client.stop_keepalive();
  // The sequence: running packets not converged (a moving arm), then seqno 0.
  VirtualClock clock;
  InMemoryNetwork net;
  auto host = net.endpoint(kHost), robot = net.endpoint(kRobot);
  std::uint32_t seq = 0;
  int n = 0;
  clock.schedule_periodic("robot", std::chrono::milliseconds(4), [&](Nanoseconds now) {
    if (++n == 60) seq = 0;  // a new session in the middle of the motion
    RobotMessage m = still_at_start(seq++, now);
    m.convergence_met = false;
    robot->send(make_robot(m).SerializeAsString(), kHost);
  });
  EgmClient strict(clock, *host, {.robot = kRobot});
  const std::string fault = fault_of(strict, move(kStart, {0.5, 0, 0, 0, 60, 0}));
  EXPECT_NE(fault.find("restarted its session during the motion"), std::string::npos) << fault;
}

// A converged arm trails its reference by up to the convergence band, so at a session's end
// in a hold the samples just before the end of the approach can lie nearer the feedback than
// the hold itself. A resume there replayed the hold from its start at every session, and a
// hold longer than \CondTime never ended (a training cycle's consolidation hold on the rig).
// A slow servo makes the trail large: the motion must end, each sample sent about once.
TEST(EgmClient, AHoldLongerThanTheCondTimeEndsWhenTheArmTrailsItsReference) {
  Cell c;
  robot_sim::SimulatedControllerConfig cfg;
  cfg.cond_time = std::chrono::milliseconds(300);
  cfg.servo_time_constant_s = 0.25;
  robot_sim::SimulatedController sim(c.clock, *c.robot, kHost, cfg);
  sim.start();
  EgmClient client(c.clock, *c.host, {.robot = kRobot});
  const JointsDeg there{10, -5, 8, 0, 50, 20};
  motion::JointTrajectory t = move(kStart, there);
  t.append(motion::JointTrajectory(motion::kEgmPeriod, std::vector<JointsDeg>(500, there)));
  const ExecuteResult r = client.execute(t);
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GE(sim.sessions_converged(), 3U) << "2 s held still with a 0.3 s CondTime";
  EXPECT_EQ(client.stats().sessions_resumed, sim.sessions_converged());
  EXPECT_LT(r.references_sent, t.size() + 20 * sim.sessions_converged())
      << "no part of the hold replayed at a session's start";
  EXPECT_LT(r.elapsed, t.duration() + std::chrono::seconds(2));
}

// A robot whose sessions keep ending before the motion gets further (each ends at once, the
// arm never takes a new reference) fails the motion instead of holding the arm for ever.
TEST(EgmClient, SessionsThatEndWithoutProgressFailTheMotion) {
  VirtualClock clock;
  InMemoryNetwork net;
  auto host = net.endpoint(kHost), robot = net.endpoint(kRobot);
  std::uint32_t seq = 0;
  int n = 0;
  // Every fifth packet ends the session converged, the next starts a new one: the host
  // gets a few references out per session, none of which the robot ever follows.
  clock.schedule_periodic("robot", std::chrono::milliseconds(4), [&](Nanoseconds now) {
    const int phase = n++ % 5;
    if (phase == 0) seq = 0;
    RobotMessage m = still_at_start(seq++, now);
    m.convergence_met = phase >= 3;
    m.mci = phase == 4 ? abb::egm::EgmMCIState::MCI_STOPPED : abb::egm::EgmMCIState::MCI_RUNNING;
    robot->send(make_robot(m).SerializeAsString(), kHost);
  });
  EgmClient client(clock, *host, {.robot = kRobot});
  const std::string fault = fault_of(client, move(kStart, {2, 0, 0, 0, 60, 0}));
  EXPECT_NE(fault.find("sessions in a row ended before the motion went past"), std::string::npos)
      << fault;
  EXPECT_LT(clock.now(), std::chrono::seconds(1));
}

// 80 ms end to end plus jitter: the feedback trails the references by the delay, so the
// reference-to-feedback bound (a cell setting) must allow for it; with it the motion runs.
TEST(EgmClient, ADelayedLinkNeedsTheCellsLargerReferenceBound) {
  robot_sim::SimulatedControllerConfig delayed;
  delayed.transport_delay = std::chrono::milliseconds(80);
  delayed.transport_jitter = std::chrono::milliseconds(20);
  motion::JointLimits fast;
  fast.max_speed_deg_per_s = {90, 90, 90, 120, 120, 160};  // primitives.yaml's move limits
  fast.max_accel_deg_per_s2 = {180, 180, 180, 270, 270, 360};
  fast.max_jerk_deg_per_s3 = {1600, 1600, 1600, 2400, 2400, 3200};
  motion::JointLimits controller;  // primitives.yaml's robot limits
  controller.max_accel_deg_per_s2 = {1500, 1500, 1500, 2500, 2500, 3000};
  controller.max_jerk_deg_per_s3 = {60000, 60000, 60000, 100000, 100000, 120000};
  const auto t = motion::TrajectoryPlanner(motion::Irb120(controller, motion::default_scoop_tcp()),
                                           fast, motion::ToolLimits{})
                     .joint_move(kStart, {60, 10, -10, 40, 30, 90});
  auto run = [&](const robot_sim::SimulatedControllerConfig& link, double bound_deg) {
    Cell c;
    robot_sim::SimulatedController sim(c.clock, *c.robot, kHost, link);
    sim.start();
    EgmClientConfig cfg{.robot = kRobot};
    cfg.max_reference_deviation_deg = bound_deg;
    EgmClient client(c.clock, *c.host, cfg);
    const ExecuteResult r = client.execute(t);
    EXPECT_LT(motion::max_joint_distance_deg(sim.joints_deg(), t.back()), 0.05);
    return r;
  };
  const double bound_deg = 5;  // measured: 3 deg holds the servo lag, 8 deg not the delay
  const ExecuteResult direct = run({}, bound_deg);  // no delay: the servo lag fits
  EXPECT_THROW(run(delayed, bound_deg), CellFault) << "the delay adds to the lag";
  const ExecuteResult r = run(delayed, 30);  // the rig's cell file at 100 ms
  EXPECT_LE(r.final_error_deg, 0.05);
  // Longer: the round trip, and jittered packets that arrive together are answered once
  // (the robot sets the pace), so the motion is slower, never faster or jumping.
  EXPECT_GT(r.elapsed, direct.elapsed + std::chrono::milliseconds(80));
  std::printf("joint move of %.2f s: %.2f s direct, %.2f s over 80 ms + 20 ms jitter\n",
              t.duration_s(), std::chrono::duration<double>(direct.elapsed).count(),
              std::chrono::duration<double>(r.elapsed).count());
}

// robot_address (a cell file's robot.address): packets from another address are counted and
// ignored, whatever they say; the robot's own, from any port, are followed.
TEST(EgmClient, RobotAddressFiltersSendersOverUdp) {
  SteadyClock clock;
  UdpTransport host("127.0.0.1", 0);
  robot_sim::UdpRobotSimulator robot({"127.0.0.1", 0}, host.local());
  std::atomic<bool> stop{false};
  std::thread real([&] { robot.run(stop); });
  // An intruder on another loopback address claims the arm is elsewhere and running.
  UdpTransport intruder("127.0.0.2", 0);
  std::thread fake([&] {
    SteadyClock own;
    for (std::uint32_t k = 0; !stop.load(); ++k) {
      RobotMessage m;
      m.seqno = k;
      m.joints_deg = {45, 10, 10, 0, 30, 0};
      intruder.send(make_robot(m).SerializeAsString(), host.local());
      own.sleep_for(std::chrono::milliseconds(2));
    }
  });
  EgmClientConfig cfg;
  cfg.robot_address = "127.0.0.1";
  cfg.feedback_timeout = std::chrono::milliseconds(1000);
  EgmClient client(clock, host, cfg);
  const JointsDeg here = client.read_feedback();
  EXPECT_LT(motion::max_joint_distance_deg(here, kStart), 1e-9)
      << "the robot's, not the intruder's";
  const auto t = move(kStart, {3, 2, -2, 0, 58, 5});
  const auto r = client.execute(t);
  stop = true;
  real.join();
  fake.join();
  EXPECT_LE(r.final_error_deg, 0.05);
  EXPECT_GT(client.stats().foreign_packets, 50U);
  EXPECT_EQ(client.stats().sessions, 1U) << "the intruder's seqnos never counted";
}
