#include <gtest/gtest.h>

#include <cmath>

#include "granular/motion/trajectory.hpp"

using namespace granular::motion;

namespace {
// Independent finite-difference rates (rest before and after).
struct Peaks {
  JointsDeg v{}, a{}, j{};
};
Peaks peaks(const JointTrajectory& t) {
  std::vector<JointsDeg> s(3, t.front());
  s.insert(s.end(), t.samples().begin(), t.samples().end());
  s.insert(s.end(), 3, t.back());
  const double dt = 0.004;
  Peaks p;
  for (std::size_t k = 0; k + 3 < s.size(); ++k)
    for (std::size_t i = 0; i < 6; ++i) {
      p.v[i] = std::max(p.v[i], std::abs(s[k + 1][i] - s[k][i]) / dt);
      p.a[i] = std::max(p.a[i], std::abs(s[k + 2][i] - 2 * s[k + 1][i] + s[k][i]) / (dt * dt));
      p.j[i] =
          std::max(p.j[i], std::abs(s[k + 3][i] - 3 * s[k + 2][i] + 3 * s[k + 1][i] - s[k][i]) /
                               (dt * dt * dt));
    }
  return p;
}

JointLimits careful() {
  JointLimits l;
  l.max_speed_deg_per_s = {40, 40, 40, 60, 60, 80};
  l.max_accel_deg_per_s2 = {60, 60, 60, 90, 90, 120};
  l.max_jerk_deg_per_s3 = {400, 400, 400, 600, 600, 800};
  return l;
}

// A robot whose hard limits allow the careful ones.
Irb120 arm() {
  JointLimits hard;
  hard.max_accel_deg_per_s2 = {1500, 1500, 1500, 2500, 2500, 3000};
  hard.max_jerk_deg_per_s3 = {60000, 60000, 60000, 100000, 100000, 120000};
  return Irb120(hard, default_scoop_tcp());
}

void expect_within(const JointTrajectory& t, const JointLimits& l, double tol = 1.05) {
  const Peaks p = peaks(t);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_LE(p.v[i], l.max_speed_deg_per_s[i] * (1 + 1e-9)) << "joint " << i + 1;
    EXPECT_LE(p.a[i], l.max_accel_deg_per_s2[i] * tol) << "joint " << i + 1;
    EXPECT_LE(p.j[i], l.max_jerk_deg_per_s3[i] * tol) << "joint " << i + 1;
  }
  for (const auto& q : t.samples()) EXPECT_TRUE(Irb120().limits().within(q, 1e-9));
}
}  // namespace

TEST(Trajectory, JointMoveMeetsEveryLimitAndEndsExactly) {
  const TrajectoryPlanner planner(arm(), careful(), ToolLimits{});
  const JointsDeg a{0, 0, 0, 0, 60, 0}, b{30, -20, 25, 90, -40, 200};
  const JointTrajectory t = planner.joint_move(a, b);
  EXPECT_EQ(t.front(), a);
  EXPECT_LT(max_joint_distance_deg(t.back(), b), 1e-12);
  EXPECT_EQ(t.period(), kEgmPeriod);
  EXPECT_NEAR(t.duration_s(), 0.004 * static_cast<double>(t.size() - 1), 1e-12);
  expect_within(t, careful());
  // The joint that had furthest to go relative to its limits sets the time: at least one
  // limit is nearly reached (the move is not needlessly slow).
  const Peaks p = peaks(t);
  double best = 0;
  for (std::size_t i = 0; i < 6; ++i)
    best = std::max({best, p.v[i] / careful().max_speed_deg_per_s[i],
                     p.a[i] / careful().max_accel_deg_per_s2[i]});
  EXPECT_GT(best, 0.9);
}

TEST(Trajectory, SpeedOverrideStretchesTheDuration) {
  const JointsDeg a{0, 0, 0, 0, 60, 0}, b{20, 10, -10, 0, 30, 0};
  const double full =
      TrajectoryPlanner(arm(), careful(), ToolLimits{}, 1.0).joint_move(a, b).duration_s();
  const double half =
      TrajectoryPlanner(arm(), careful(), ToolLimits{}, 0.5).joint_move(a, b).duration_s();
  EXPECT_NEAR(half, 2 * full, 0.01);
  EXPECT_THROW(TrajectoryPlanner(arm(), careful(), ToolLimits{}, 0.0), std::invalid_argument);
  EXPECT_THROW(TrajectoryPlanner(arm(), careful(), ToolLimits{}, 1.5), std::invalid_argument);
}

TEST(Trajectory, NeverCommandsOutsideTheJointLimits) {
  const TrajectoryPlanner planner(arm(), careful(), ToolLimits{});
  EXPECT_THROW((void)planner.joint_move({0, 0, 0, 0, 60, 0}, {0, 0, 75, 0, 60, 0}), PlanningError);
  JointTrajectory bad(kEgmPeriod, {{0, 0, 0, 0, 60, 0}, {0, 0, 0, 0, 125, 0}});
  EXPECT_THROW(planner.check(bad), PlanningError);
  // A jump within the limits breaks the rate limits.
  JointTrajectory jump(kEgmPeriod, {{0, 0, 0, 0, 60, 0}, {0, 0, 0, 0, 70, 0}});
  EXPECT_THROW(planner.check(jump), PlanningError);
}

TEST(Trajectory, LinearMoveIsStraightAndWithinLimits) {
  const Irb120 robot = arm();
  const TrajectoryPlanner planner(robot, careful(), ToolLimits{});
  const JointsDeg from{0, 10, 10, 0, 70, 0};
  const Eigen::Isometry3d start = robot.scoop_pose_in_base(from);
  Eigen::Isometry3d goal = start;
  goal.translation() += Eigen::Vector3d(40, -30, 20);
  goal.linear() =
      goal.linear() * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const JointTrajectory t = planner.linear_move(from, goal);
  const Eigen::Vector3d p0 = start.translation(), p1 = goal.translation();
  for (const auto& q : t.samples()) {
    const Eigen::Vector3d p = robot.scoop_pose_in_base(q).translation();
    const Eigen::Vector3d d = (p1 - p0).normalized();
    EXPECT_LT(((p - p0) - d * d.dot(p - p0)).norm(), 1e-6);
  }
  EXPECT_LT((robot.scoop_pose_in_base(t.back()).translation() - p1).norm(), 1e-6);
  expect_within(t, careful());
  // Tool speed limit: 50 mm/s default.
  double vmax = 0;
  for (std::size_t k = 1; k < t.size(); ++k)
    vmax = std::max(vmax, (robot.scoop_pose_in_base(t.samples()[k]).translation() -
                           robot.scoop_pose_in_base(t.samples()[k - 1]).translation())
                                  .norm() /
                              0.004);
  EXPECT_LE(vmax, ToolLimits{}.max_speed_mm_per_s * 1.0001);
}

TEST(Trajectory, AppendKeepsContinuityAndMarks) {
  const TrajectoryPlanner planner(arm(), careful(), ToolLimits{});
  JointTrajectory a = planner.joint_move({0, 0, 0, 0, 60, 0}, {10, 0, 0, 0, 60, 0});
  a.mark("first");
  const JointTrajectory b = planner.joint_move({10, 0, 0, 0, 60, 0}, {10, 5, 0, 0, 60, 0});
  const std::size_t na = a.size();
  a.append(b);
  EXPECT_EQ(a.size(), na + b.size() - 1);
  ASSERT_EQ(a.marks().size(), 1U);
  EXPECT_EQ(a.marks()[0].index, na - 1);
  EXPECT_THROW(a.append(planner.joint_move({0, 0, 0, 0, 60, 0}, {1, 0, 0, 0, 60, 0})),
               std::invalid_argument);
}

TEST(Trajectory, MoveLimitsAboveTheRobotsAreRefused) {
  EXPECT_THROW(TrajectoryPlanner(Irb120(), careful(), ToolLimits{}),
               std::invalid_argument);  // 60 > 50 deg/s^2
}

TEST(Trajectory, MinJerkDurationMeetsEachPeak) {
  const double t = min_jerk_duration_s(100, 50, 1000, 1e6);
  EXPECT_NEAR(t, 1.875 * 100 / 50, 1e-12);
  EXPECT_EQ(min_jerk_duration_s(0, 1, 1, 1), 0);
  EXPECT_DOUBLE_EQ(min_jerk(0), 0);
  EXPECT_DOUBLE_EQ(min_jerk(1), 1);
  EXPECT_DOUBLE_EQ(min_jerk(0.5), 0.5);
}
