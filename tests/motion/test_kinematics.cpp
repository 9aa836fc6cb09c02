// IRB120 kinematics against an independent reference: the standard DH table of
// docs/reference/irb120.md, written out here separately from the library's URDF chain.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "granular/common/angles.hpp"
#include "granular/motion/irb120.hpp"

using namespace granular::motion;

namespace {
using granular::deg_to_rad;
using granular::pi;

Eigen::Isometry3d dh_forward(const JointsDeg& q) {
  struct Row {
    double a, alpha, d, offset;
  };
  const Row rows[6] = {{0, -pi / 2, 290, 0}, {270, 0, 0, -pi / 2}, {70, -pi / 2, 0, 0},
                       {0, pi / 2, 302, 0},  {0, -pi / 2, 0, 0},   {0, 0, 72, pi}};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 6; ++i) {
    const double th = deg_to_rad(q[i]) + rows[i].offset;
    Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
    a.linear() = (Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ())).toRotationMatrix();
    Eigen::Isometry3d tz = Eigen::Isometry3d::Identity();
    tz.translation() = Eigen::Vector3d(rows[i].a, 0, rows[i].d);  // Tz(d) Tx(a) after Rz
    Eigen::Isometry3d rx = Eigen::Isometry3d::Identity();
    rx.linear() = Eigen::AngleAxisd(rows[i].alpha, Eigen::Vector3d::UnitX()).toRotationMatrix();
    t = t * a * tz * rx;
  }
  return t;
}

double rotation_error_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

JointsDeg random_joints(std::mt19937& g, const JointLimits& l, double margin = 0) {
  JointsDeg q{};
  for (std::size_t i = 0; i < 6; ++i)
    q[i] = std::uniform_real_distribution<double>(l.min_deg[i] + margin, l.max_deg[i] - margin)(g);
  return q;
}
}  // namespace

TEST(Irb120, ForwardMatchesTheDhTable) {
  const Irb120 robot;
  std::mt19937 g(7);
  for (int n = 0; n < 5000; ++n) {
    const JointsDeg q = random_joints(g, robot.limits());
    const Eigen::Isometry3d a = robot.forward(q), b = dh_forward(q);
    ASSERT_LT((a.translation() - b.translation()).norm(), 1e-9);
    ASSERT_LT(rotation_error_rad(a.linear(), b.linear()), 1e-12);
  }
}

TEST(Irb120, ZeroPoseIsTheReferenceSheets) {
  const Eigen::Isometry3d t = Irb120().forward({0, 0, 0, 0, 0, 0});
  EXPECT_NEAR(t.translation().x(), 374, 1e-9);
  EXPECT_NEAR(t.translation().y(), 0, 1e-9);
  EXPECT_NEAR(t.translation().z(), 630, 1e-9);
  EXPECT_NEAR(t.linear().col(2).x(), 1.0, 1e-12);  // tool0 z along base +x
}

TEST(Irb120, ScoopTcpIsLevelWithTheFlangeDown) {
  const Irb120 robot;
  const JointsDeg q{0, 0, 0, 0, 90, 0};
  const Eigen::Isometry3d tool0 = robot.forward(q);
  ASSERT_NEAR(tool0.linear().col(2).z(), -1.0, 1e-12);  // flange points down
  const Eigen::Isometry3d scoop = robot.scoop_pose_in_base(q);
  EXPECT_NEAR(scoop.linear().col(2).z(), 1.0, 1e-12);  // scoop +z up
  EXPECT_NEAR(scoop.linear().col(0).x(), 1.0, 1e-12);  // lip along base +x
  EXPECT_NEAR((scoop.translation() - tool0.translation()).norm(), 140.0, 1e-9);
  EXPECT_NEAR(scoop.translation().z(), tool0.translation().z() - 140.0, 1e-9);
  // The free function is the default model's.
  EXPECT_LT((scoop_pose_in_base(q).matrix() - scoop.matrix()).norm(), 1e-12);
}

TEST(Irb120, InverseRecoversRandomPosesToTheDhTable) {
  const Irb120 robot;
  std::mt19937 g(11);
  int checked = 0;
  for (int n = 0; n < 4000; ++n) {
    const JointsDeg q = random_joints(g, robot.limits());
    if (std::abs(q[4]) < 1.0) continue;  // near the wrist singularity q4/q6 are ill-conditioned
    const Eigen::Isometry3d target = dh_forward(q);
    const std::vector<JointsDeg> all = robot.inverse_all(target);
    ASSERT_EQ(all.size(), 8U);
    for (const JointsDeg& s : all) {
      const Eigen::Isometry3d back = dh_forward(s);
      ASSERT_LT((back.translation() - target.translation()).norm(), 1e-6);
      ASSERT_LT(rotation_error_rad(back.linear(), target.linear()), 1e-9);
    }
    // The nearest in-limit solution to the original joints is the original (axis 6 too).
    const JointsDeg near = robot.inverse(target, q);
    ASSERT_LT(max_joint_distance_deg(near, q), 1e-6);
    ++checked;
  }
  EXPECT_GT(checked, 3000);
}

TEST(Irb120, InverseResultsAlwaysWithinLimitsOrAClearError) {
  const Irb120 robot;
  std::mt19937 g(3);
  JointLimits wide;
  wide.min_deg = {-180, -180, -180, -180, -180, -400};
  wide.max_deg = {180, 180, 180, 180, 180, 400};
  int outside = 0, solved = 0;
  for (int n = 0; n < 3000; ++n) {
    const JointsDeg q = random_joints(g, wide);
    const Eigen::Isometry3d target = robot.forward(q);
    try {
      const JointsDeg s = robot.inverse(target, JointsDeg{0, 0, 0, 0, 45, 0});
      for (double v : s) ASSERT_TRUE(std::isfinite(v));
      ASSERT_TRUE(robot.limits().within(s));
      ASSERT_LT((robot.forward(s).translation() - target.translation()).norm(), 1e-6);
      ++solved;
    } catch (const KinematicsError& e) {
      if (e.kind() == KinematicsError::Kind::kOutsideLimits) ++outside;
    }
  }
  EXPECT_GT(solved, 100);
  EXPECT_GT(outside, 10);
}

TEST(Irb120, UnreachableAndSingularPosesAreClearErrors) {
  const Irb120 robot;
  Eigen::Isometry3d far = robot.forward({0, 0, 0, 0, 0, 0});
  far.translation() = Eigen::Vector3d(900, 0, 300);
  try {
    (void)robot.inverse(far, {0, 0, 0, 0, 45, 0});
    FAIL() << "no error for an unreachable pose";
  } catch (const KinematicsError& e) {
    EXPECT_EQ(e.kind(), KinematicsError::Kind::kUnreachable);
    EXPECT_NE(std::string(e.what()).find("out of reach"), std::string::npos);
  }
  // Wrist singular: q5 = 0.
  try {
    (void)robot.inverse(robot.forward({10, 20, -10, 30, 0, 40}), {10, 20, -10, 30, 5, 40});
    FAIL() << "no error for a wrist-singular pose";
  } catch (const KinematicsError& e) {
    EXPECT_EQ(e.kind(), KinematicsError::Kind::kSingular);
  }
  // Shoulder singular: wrist centre on axis 1.
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(0, 0, 700 + 72);
  EXPECT_THROW((void)robot.inverse_all(up), KinematicsError);
  Eigen::Isometry3d nan = far;
  nan.translation().x() = std::nan("");
  EXPECT_THROW((void)robot.inverse(nan, {0, 0, 0, 0, 45, 0}), KinematicsError);
}

TEST(Irb120, AxisSixUsesItsWholeRange) {
  const Irb120 robot;
  const JointsDeg q{5, 10, 20, 30, 40, 350};
  const JointsDeg s = robot.inverse(robot.forward(q), {5, 10, 20, 30, 40, 340});
  EXPECT_NEAR(s[5], 350, 1e-6);
  const JointsDeg s2 = robot.inverse(robot.forward(q), {5, 10, 20, 30, 40, -20});
  EXPECT_NEAR(s2[5], -10, 1e-6);
}

TEST(Irb120, InvalidLimitsAreRefused) {
  JointLimits l;
  l.min_deg[2] = 80;
  EXPECT_THROW(Irb120(l, default_scoop_tcp()), std::invalid_argument);
  JointLimits r;
  r.max_speed_deg_per_s[0] = 0;
  EXPECT_THROW(Irb120(r, default_scoop_tcp()), std::invalid_argument);
}
