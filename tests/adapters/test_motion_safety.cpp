// The speed scale and the keep-out check applied to every planned motion.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/adapters/motion_safety.hpp"
#include "granular/motion/primitives.hpp"

namespace ga = granular::adapters;
namespace gm = granular::motion;

namespace {

double max_step_deg(const gm::JointTrajectory& t) {
  double m = 0;
  for (std::size_t i = 1; i < t.size(); ++i)
    for (std::size_t j = 0; j < 6; ++j)
      m = std::max(m, std::abs(t.samples()[i][j] - t.samples()[i - 1][j]));
  return m;
}

}  // namespace

TEST(MotionSafety, ASpeedScaleReplaysTheSamePathSlower) {
  const gm::Primitives p = gm::Primitives::load_default();
  const gm::JointsDeg start{10, 5, 5, 0, 50, 0};
  const gm::JointTrajectory t = p.home(start);
  ASSERT_GT(t.size(), 10u);
  const gm::JointTrajectory slow = ga::scale_speed(t, 0.25);
  EXPECT_NEAR(slow.duration_s(), t.duration_s() / 0.25, 0.005);
  EXPECT_EQ(slow.front(), t.front());
  EXPECT_EQ(slow.back(), t.back());
  EXPECT_NEAR(max_step_deg(slow), 0.25 * max_step_deg(t), 0.02 * max_step_deg(t) + 1e-9);
  EXPECT_EQ(ga::scale_speed(t, 1.0).size(), t.size());
  EXPECT_THROW((void)ga::scale_speed(t, 0.05), std::invalid_argument);
  EXPECT_THROW((void)ga::scale_speed(t, 1.2), std::invalid_argument);
}

TEST(MotionSafety, AKeepOutBoxOnThePathIsNamedAndOneBesideItIsNot) {
  const gm::Primitives p = gm::Primitives::load_default();
  const gm::JointTrajectory t = p.home({10, 5, 5, 0, 50, 0});
  const granular::supervisor::ScooperConfig scooper{30, 18, 8, 140, 800};
  // A box around where the scoop ends (home, above the source): violated.
  const Eigen::Vector3d end = (p.robot().forward(t.back()) * p.robot().tcp()).translation();
  const granular::supervisor::KeepOutBox on_path{
      "probe", {end.x() - 5, end.y() - 5, end.z() - 5}, {end.x() + 5, end.y() + 5, end.z() + 5}};
  const auto v = ga::keep_out_violation(p.robot(), t, scooper, {on_path});
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->find("keep-out box probe"), std::string::npos) << *v;
  // A box far behind the robot: clear.
  const granular::supervisor::KeepOutBox behind{"wall", {-900, -900, 0}, {-700, 900, 900}};
  EXPECT_FALSE(ga::keep_out_violation(p.robot(), t, scooper, {behind}).has_value());
  EXPECT_FALSE(ga::keep_out_violation(p.robot(), t, scooper, {}).has_value());
}
