// Pile-building strokes as perception plans them (from material around the container
// toward the wall point nearest the main centroid, all directions) must all plan within
// the robot's limits, and each must still be the plough the world responds to: the blade
// rides the floor along the requested segment, heel first.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/motion/primitives.hpp"

using namespace granular::motion;

namespace {

const Primitives& prims() {
  static const Primitives p = Primitives::load_default();
  return p;
}

Eigen::Vector2d polar(double r_mm, double deg) {
  return {r_mm * std::cos(granular::deg_to_rad_stepwise(deg)),
          r_mm * std::sin(granular::deg_to_rad_stepwise(deg))};
}

double distance_to_line(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = (b - a).normalized();
  const Eigen::Vector2d v = p - a;
  return std::abs(v.x() * d.y() - v.y() * d.x());
}

std::size_t mark_index(const JointTrajectory& t, const std::string& name) {
  for (const auto& m : t.marks())
    if (m.name == name) return m.index;
  ADD_FAILURE() << "no mark " << name;
  return 0;
}

struct StrokeCase {
  double wall_deg;   // direction of perception's wall point W (usable radius 20.5 mm)
  double start_deg;  // direction of the contour point the stroke starts from
  double start_r_mm;
};

// Every plan is within the robot's limits and, while the blade is on the floor, the
// blade's centre is on the requested line at the floor clearance and moves heel first
// (the world ploughs when the motion along the scoop's +x is below 0.2 of the speed).
void expect_plough(const PileStrokePlan& plan, const Eigen::Vector2d& from,
                   const Eigen::Vector2d& to) {
  const auto& s = prims().settings();
  EXPECT_NO_THROW(prims().planner().check(plan.trajectory));
  for (const auto& q : plan.trajectory.samples())
    ASSERT_TRUE(prims().robot().limits().within(q, 1e-9));
  EXPECT_LE(plan.start_mm.norm(), s.pile_start_max_radius_mm + 1e-9);
  EXPECT_LE(plan.end_mm.norm(), s.pile_max_radius_mm + 1e-9);
  EXPECT_GE((plan.end_mm - plan.start_mm).norm(), s.pile_min_length_mm);
  EXPECT_EQ(plan.turn_deg, 0.0);
  // The end is pulled toward the start only: the stroke runs the requested way.
  EXPECT_GT((plan.end_mm - plan.start_mm).dot(to - from), 0.0);
  const std::size_t k0 = mark_index(plan.trajectory, "scrape:stroke"),
                    k1 = mark_index(plan.trajectory, "scrape:lifted");
  ASSERT_LT(k0 + 10, k1);
  const Eigen::Vector3d lip_local(s.scoop.lip_x_mm(), 0, 0);
  int on_floor = 0;
  double floor_mm = 0, lip_first_mm = 0;  // blade travel on the floor, and lip first
  Eigen::Vector2d last(0, 0);
  bool have_last = false;
  for (std::size_t k = k0; k <= k1; ++k) {
    const Eigen::Isometry3d pose = prims().scoop_in_source(plan.trajectory.samples()[k]);
    const Eigen::Vector3d lip = pose * lip_local;
    if (lip.z() > s.lip_clearance_mm + 0.01) {
      have_last = false;
      continue;
    }
    ++on_floor;
    EXPECT_LT(distance_to_line(lip.head<2>(), plan.start_mm, plan.end_mm), 0.5) << k;
    if (have_last) {
      const Eigen::Vector2d move = lip.head<2>() - last;
      const Eigen::Vector2d ex = pose.linear().col(0).head<2>().normalized();
      floor_mm += move.norm();
      if (move.norm() > 1e-9 && move.normalized().dot(ex) >= 0.2) lip_first_mm += move.norm();
    }
    last = lip.head<2>();
    have_last = true;
  }
  // Touch-down and lift-off nudge the blade a hair lip first; the stroke itself is heel first.
  EXPECT_GT(floor_mm, 0.8 * (plan.end_mm - plan.start_mm).norm());
  EXPECT_LT(lip_first_mm, 0.02 * floor_mm);
  EXPECT_GT(on_floor, 50);
}

}  // namespace

TEST(PileStrokes, PerceptionsStrokesFromEveryDirectionPlanWithinLimits) {
  // W every 45 deg around the container; starts across the container, and off to either
  // side, at contour points as perception finds them (inside its usable radius 20.5 mm).
  std::vector<StrokeCase> cases;
  for (double w = 0; w < 360; w += 45)
    for (double off : {-70.0, 0.0, 70.0})
      cases.push_back({w, w + 180 + off, off == 0 ? 15.0 : 18.0});
  int turned_scoop = 0;
  for (const StrokeCase& c : cases) {
    const Eigen::Vector2d from = polar(c.start_r_mm, c.start_deg), to = polar(20.5, c.wall_deg);
    SCOPED_TRACE(testing::Message()
                 << "W at " << c.wall_deg << " deg, start at " << c.start_deg << " deg");
    PileStrokePlan plan;
    try {
      plan = prims().pile_stroke(prims().home_joints(), from, to);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    expect_plough(plan, from, to);
    if (plan.yaw_offset_deg != 0) ++turned_scoop;
  }
  // Straight along the arm (lip toward or away from the base) needs a turned scoop.
  EXPECT_GT(turned_scoop, 0);
}

TEST(PileStrokes, TheSteepLipTowardTheBaseStrokeIsWristSingularButItsPileStrokePlans) {
  // W straight ahead of the base: heel first toward +x puts the lip toward the base.
  const Eigen::Vector2d from(-15, 0), to(16, 0);
  EXPECT_THROW((void)prims().scrape(prims().home_joints(), from, to, 65), PlanningError);
  const PileStrokePlan plan = prims().pile_stroke(prims().home_joints(), from, to);
  EXPECT_NE(plan.yaw_offset_deg, 0.0);
  expect_plough(plan, from, to);
}

TEST(PileStrokes, PlansFromWhereTheLastStrokeLeftTheArm) {
  // The supervisor chains strokes: each starts from the joints the previous one ended at.
  JointsDeg q = prims().home_joints();
  for (double w : {0.0, 180.0, 90.0, 270.0}) {
    const Eigen::Vector2d from = polar(15, w + 180), to = polar(20.5, w);
    const PileStrokePlan plan = prims().pile_stroke(q, from, to);
    EXPECT_LT(max_joint_distance_deg(plan.trajectory.front(), q), 1e-9);
    expect_plough(plan, from, to);
    q = plan.trajectory.back();
  }
}

TEST(PileStrokes, TooShortAfterClampingIsAUsageError) {
  // Both ends beyond the usable radius in the same direction clamp to one point.
  EXPECT_THROW((void)prims().pile_stroke(prims().home_joints(), {25, 0}, {30, 0}),
               granular::UsageError);
}
