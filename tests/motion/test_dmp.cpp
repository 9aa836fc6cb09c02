#include <gtest/gtest.h>

#include <cmath>

#include "granular/common/angles.hpp"
#include "granular/motion/dmp.hpp"
#include "granular/motion/primitives.hpp"

using namespace granular::motion;

namespace {
Demonstration synthetic() {
  Demonstration d;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.01;
    Eigen::VectorXd y(2);
    const double u = t / 3.0, s = u * u * u * (10 - 15 * u + 6 * u * u);
    y << 10 + 20 * s + 5 * std::sin(granular::pi * u), -3 * std::sin(2 * granular::pi * u);
    d.t_s.push_back(t);
    d.y.push_back(y);
  }
  return d;
}
}  // namespace

TEST(Dmp, ReproducesItsDemonstration) {
  const Demonstration d = synthetic();
  const Dmp dmp = Dmp::fit(d);
  const auto r = dmp.rollout(d.y.front(), d.y.back(), 3.0, 0.01);
  ASSERT_EQ(r.size(), d.y.size());
  double worst = 0;
  for (std::size_t k = 0; k < r.size(); ++k) worst = std::max(worst, (r[k] - d.y[k]).norm());
  EXPECT_LT(worst, 0.2);
}

TEST(Dmp, GeneralisesToNewStartGoalAndDuration) {
  const Demonstration d = synthetic();
  const Dmp dmp = Dmp::fit(d);
  Eigen::VectorXd start(2), goal(2);
  start << 0, 1;
  goal << 50, 4;
  const auto r = dmp.rollout(start, goal, 5.0, 0.004);
  EXPECT_EQ(r.size(), 1251U);
  EXPECT_LT((r.front() - start).norm(), 1e-12);
  EXPECT_LT((r.back() - goal).norm(), 0.5);
  // Smooth: no step larger than a few times the mean step.
  double total = 0, biggest = 0;
  for (std::size_t k = 1; k < r.size(); ++k) {
    total += (r[k] - r[k - 1]).norm();
    biggest = std::max(biggest, (r[k] - r[k - 1]).norm());
  }
  EXPECT_LT(biggest, 5 * total / static_cast<double>(r.size()));
  EXPECT_THROW((void)dmp.rollout(start, goal, 0, 0.004), std::invalid_argument);
  EXPECT_THROW((void)dmp.rollout(Eigen::VectorXd(3), goal, 1, 0.004), std::invalid_argument);
}

TEST(Dmp, RefusesBadDemonstrations) {
  Demonstration d = synthetic();
  d.t_s[5] = d.t_s[4];
  EXPECT_THROW((void)Dmp::fit(d), std::invalid_argument);
  Demonstration tiny;
  tiny.t_s = {0, 1};
  tiny.y = {Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1)};
  EXPECT_THROW((void)Dmp::fit(tiny), std::invalid_argument);
}

TEST(StrokePrimitive, ReproducesTheShippedDemonstrations) {
  const PrimitiveSettings s =
      PrimitiveSettings::load(default_motion_data_dir() / "primitives.yaml");
  for (const auto& file : {s.scoop_demo, s.scrape_demo}) {
    const auto demo = load_pose_csv(file);
    const StrokePrimitive prim(demo, s.scoop);
    const double duration = demo.back().t_s - demo.front().t_s;
    const auto poses =
        prim.plan(prim.demo_start_mm(), prim.demo_end_mm(), prim.demo_pitch_deg(), duration, 0.0);
    // Compare at the demonstration's times (10 ms) with the plan (4 ms): nearest sample.
    double worst_mm = 0, worst_deg = 0;
    for (const auto& d : demo) {
      const auto k = static_cast<std::size_t>(std::llround((d.t_s - demo.front().t_s) / 0.004));
      const auto& p = poses[std::min(k, poses.size() - 1)];
      worst_mm = std::max(worst_mm, (p.translation() - d.pose.translation()).norm());
      worst_deg = std::max(
          worst_deg, granular::rad_to_deg(
                         Eigen::AngleAxisd(p.linear().transpose() * d.pose.linear()).angle()));
    }
    EXPECT_LT(worst_mm, 1.0) << file;
    EXPECT_LT(worst_deg, 1.0) << file;
  }
}

TEST(StrokePrimitive, GeneralisesToANewStrokeAndKeepsTheBladeOffTheFloor) {
  const PrimitiveSettings s =
      PrimitiveSettings::load(default_motion_data_dir() / "primitives.yaml");
  const StrokePrimitive prim(load_pose_csv(s.scoop_demo), s.scoop);
  const Eigen::Vector2d a(0, -5), b(10, 12);  // another direction and length
  const double pitch = 35;
  const auto poses = prim.plan(a, b, pitch, 6.0, 0.15);
  EXPECT_EQ(poses.size(), 1501U);
  const Eigen::Vector3d lip_local(s.scoop.lip_x_mm(), 0, 0);
  double min_z = 1e9, max_contact_pitch = 0;
  Eigen::Vector2d first_contact(1e9, 1e9), last_contact(0, 0);
  bool seen = false;
  for (const auto& p : poses) {
    const Eigen::Vector3d lip = p * lip_local;
    min_z = std::min(min_z, lip.z());
    if (lip.z() < 0.5) {
      if (!seen) first_contact = lip.head<2>();
      seen = true;
      last_contact = lip.head<2>();
      const double tilt = granular::rad_to_deg(std::asin(-p.linear().col(0).z()));
      max_contact_pitch = std::max(max_contact_pitch, tilt);
    }
  }
  ASSERT_TRUE(seen);
  EXPECT_GE(min_z, 0.15 - 1e-9);
  EXPECT_LT((first_contact - a).norm(), 1.5);
  EXPECT_LT((last_contact - b).norm(), 1.5);
  EXPECT_NEAR(max_contact_pitch, pitch, 1.5);
}
