#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/motion/primitives.hpp"

using namespace granular::motion;

namespace {
const Primitives& prims() {
  static const Primitives p = Primitives::load_default();
  return p;
}

double tilt_deg(const Eigen::Isometry3d& scoop) {  // angle the lip is lowered by
  return granular::rad_to_deg(
      std::atan2(-scoop.linear().col(0).z(), scoop.linear().col(0).head<2>().norm()));
}
double level_error_deg(const Eigen::Isometry3d& scoop) {
  return granular::rad_to_deg(std::acos(std::clamp(scoop.linear().col(2).z(), -1.0, 1.0)));
}

// Every primitive: starts at `from`, 4 ms samples, inside the robot limits (own finite
// differences), the scoop never below the source floor clearance nor through its wall.
void expect_safe(const JointTrajectory& t, const JointsDeg& from) {
  const auto& l = prims().settings().robot_limits;
  ASSERT_FALSE(t.empty());
  EXPECT_LT(max_joint_distance_deg(t.front(), from), 1e-9);
  EXPECT_EQ(t.period(), kEgmPeriod);
  const double dt = 0.004;
  for (std::size_t k = 0; k < t.size(); ++k) {
    ASSERT_TRUE(prims().robot().limits().within(t.samples()[k], 1e-9)) << k;
    if (k >= 1) {
      for (std::size_t i = 0; i < 6; ++i) {
        ASSERT_LE(std::abs(t.samples()[k][i] - t.samples()[k - 1][i]) / dt,
                  l.max_speed_deg_per_s[i] * (1 + 1e-9));
      }
    }
    if (k >= 2) {
      for (std::size_t i = 0; i < 6; ++i) {
        ASSERT_LE(std::abs(t.samples()[k][i] - 2 * t.samples()[k - 1][i] + t.samples()[k - 2][i]) /
                      (dt * dt),
                  l.max_accel_deg_per_s2[i] * 1.05);
      }
    }
    ASSERT_NO_THROW(
        prims().check_container_clearance(prims().scoop_in_source(t.samples()[k]), "test"))
        << k;
  }
}
}  // namespace

TEST(Primitives, HomeIsLevelAboveTheSource) {
  const Eigen::Isometry3d s = prims().scoop_in_source(prims().home_joints());
  EXPECT_NEAR(s.translation().x(), 0, 1e-6);
  EXPECT_NEAR(s.translation().z(), prims().settings().home_height_mm, 1e-6);
  EXPECT_LT(level_error_deg(s), 1e-6);
  const JointsDeg away{40, 10, 10, 0, 60, 0};
  const JointTrajectory t = prims().home(away);
  expect_safe(t, away);
  EXPECT_LT(max_joint_distance_deg(t.back(), prims().home_joints()), 1e-6);
  EXPECT_GT(t.duration_s(), 0.5);
}

TEST(Primitives, HomeUnwindsAxisSixBesideTheOtherAxesTravel) {
  // Over the target after emptying, and the same pose with axis 6 a full turn further (as a
  // pour or a shake can leave it): home reaches the exact home joints from both.
  const JointsDeg unwound = prims().transfer_and_empty(prims().home_joints()).back();
  JointsDeg wound = unwound;
  wound[5] -= 360.0;
  ASSERT_TRUE(prims().robot().limits().within(wound, 1e-9));
  const JointTrajectory plain = prims().home(unwound);
  const JointTrajectory t = prims().home(wound);
  expect_safe(t, wound);
  EXPECT_LT(max_joint_distance_deg(t.back(), prims().home_joints()), 1e-6);
  const double unwind_s = prims().planner().joint_move(wound, prims().home_joints()).duration_s();
  // The rise out of the target (under a second) and the unwinding move, not the travel home
  // and then the unwinding (over 6 s before).
  EXPECT_LE(t.duration_s(), unwind_s + 1.0);
  EXPECT_LT(t.duration_s(), plain.duration_s() + unwind_s - 1.0);
  EXPECT_DOUBLE_EQ(prims().home(prims().home_joints()).duration_s(), 0.0);
}

TEST(Primitives, ApproachHoversLevelAtHoverHeight) {
  const JointTrajectory t = prims().approach(prims().home_joints(), {10, -5});
  expect_safe(t, prims().home_joints());
  const Eigen::Isometry3d s = prims().scoop_in_source(t.back());
  EXPECT_NEAR(s.translation().x(), 10, 1e-6);
  EXPECT_NEAR(s.translation().y(), -5, 1e-6);
  EXPECT_NEAR(s.translation().z(), prims().settings().hover_height_mm, 1e-6);
  EXPECT_LT(level_error_deg(s), 1e-6);
  EXPECT_THROW((void)prims().approach(prims().home_joints(), {40, 0}), granular::UsageError);
}

TEST(Primitives, ScoopScrapesTheBottomAtThePitchAndLifts) {
  const auto& demo = prims().scoop_demo();
  const JointsDeg from = prims().approach(prims().home_joints()).back();
  const double pitch = 30;
  const JointTrajectory t = prims().scoop(from, demo.demo_start_mm(), demo.demo_end_mm(), pitch);
  expect_safe(t, from);
  const Eigen::Vector3d lip_local(prims().settings().scoop.lip_x_mm(), 0, 0);
  double min_lip = 1e9, contact_pitch = 0;
  int contact = 0;
  for (const auto& q : t.samples()) {
    const Eigen::Isometry3d s = prims().scoop_in_source(q);
    const double z = (s * lip_local).z();
    min_lip = std::min(min_lip, z);
    if (z < 0.3) {
      ++contact;
      contact_pitch = std::max(contact_pitch, tilt_deg(s));
    }
  }
  EXPECT_NEAR(min_lip, prims().settings().lip_clearance_mm, 0.02);
  EXPECT_GT(contact, 250);  // > 1 s riding the floor
  EXPECT_NEAR(contact_pitch, pitch, 1.0);
  const Eigen::Isometry3d end = prims().scoop_in_source(t.back());
  EXPECT_LT(level_error_deg(end), 1e-3);
  EXPECT_GE(end.translation().z(), prims().settings().hover_height_mm - 1e-6);
  EXPECT_THROW((void)prims().scoop(from, {0, 0}, {10, 0}, 80), granular::UsageError);
  EXPECT_THROW((void)prims().scoop(from, {-30, 0}, {30, 0}, 25), PlanningError);  // hits the wall
}

TEST(Primitives, TryScoopReturnsThePlanOrWhyNot) {
  const auto& demo = prims().scoop_demo();
  const JointsDeg from = prims().approach(prims().home_joints()).back();
  const Planned<JointTrajectory> ok =
      prims().try_scoop(from, demo.demo_start_mm(), demo.demo_end_mm(), 30);
  ASSERT_TRUE(ok.ok());
  const JointTrajectory thrown = prims().scoop(from, demo.demo_start_mm(), demo.demo_end_mm(), 30);
  EXPECT_EQ(ok->samples(), thrown.samples());  // the throwing form is the same plan
  const Planned<JointTrajectory> wall = prims().try_scoop(from, {-30, 0}, {30, 0}, 25);
  ASSERT_FALSE(wall.ok());
  EXPECT_EQ(wall.failure().kind, PlanFailureKind::kClearance);
  EXPECT_NE(wall.failure().reason.find("wall"), std::string::npos);
  try {
    (void)prims().scoop(from, {-30, 0}, {30, 0}, 25);
    ADD_FAILURE() << "scoop() planned a path through the wall";
  } catch (const PlanningError& e) {
    EXPECT_EQ(e.what(), wall.failure().reason);  // the same message as the failure
  }
  EXPECT_THROW((void)prims().try_scoop(from, {0, 0}, {10, 0}, 80), granular::UsageError);
}

TEST(Planned, ValueOrThrowThrowsTheKindsException) {
  EXPECT_EQ(Planned<int>(4).value_or_throw(), 4);
  EXPECT_THROW(
      (void)Planned<int>(PlanFailure{PlanFailureKind::kRateLimit, "fast"}).value_or_throw(),
      RateLimitError);
  try {
    (void)Planned<int>(PlanFailure{PlanFailureKind::kClearance, "wall"}).value_or_throw();
    ADD_FAILURE() << "no exception";
  } catch (const RateLimitError&) {
    ADD_FAILURE() << "a clearance failure is not a rate limit";
  } catch (const PlanningError& e) {
    EXPECT_STREQ(e.what(), "wall");
  }
}

TEST(Primitives, ScrapeBuildsAPileWithTheBladeJustOverTheFloor) {
  const auto& demo = prims().scrape_demo();
  EXPECT_NEAR(std::abs(demo.yaw_offset_deg()), 180, 1);  // heel first
  const JointsDeg from = prims().approach(prims().home_joints()).back();
  const JointTrajectory t = prims().scrape(from, {20, 8}, {-6, 2}, 45);
  expect_safe(t, from);
  double min_lip = 1e9;
  for (const auto& q : t.samples())
    min_lip = std::min(min_lip, (prims().scoop_in_source(q) * Eigen::Vector3d(15, 0, 0)).z());
  EXPECT_GE(min_lip, 0.1 - 1e-9);
  EXPECT_LE(min_lip, 0.2);
}

TEST(Primitives, BulkPourReachesTheAngleOverTheSourceAndReturnsLevel) {
  const JointsDeg from = prims().home_joints();
  const JointTrajectory slow = prims().bulk_pour(from, 60, 0.2);
  const JointTrajectory fast = prims().bulk_pour(from, 60, 1.0);
  expect_safe(slow, from);
  expect_safe(fast, from);
  double max_tilt = 0;
  for (const auto& q : slow.samples()) {
    const Eigen::Isometry3d s = prims().scoop_in_source(q);
    max_tilt = std::max(max_tilt, tilt_deg(s));
    const Eigen::Vector3d lip = s * Eigen::Vector3d(15, 0, 0);
    EXPECT_LT(lip.head<2>().norm(),
              prims().cell().source.inner_diameter_mm / 2);  // pours back into the source
  }
  EXPECT_NEAR(max_tilt, 60, 0.05);
  EXPECT_LT(level_error_deg(prims().scoop_in_source(slow.back())), 1e-3);
  EXPECT_LT(fast.duration_s(), slow.duration_s());
  // The named instants are there and in order.
  std::size_t tilted = 0, returning = 0;
  for (const auto& m : slow.marks()) {
    if (m.name == "tilted") tilted = m.index;
    if (m.name == "returning") returning = m.index;
  }
  EXPECT_NEAR(tilt_deg(prims().scoop_in_source(slow.samples()[tilted])), 60, 1e-3);
  EXPECT_NEAR(static_cast<double>(returning - tilted) * 0.004, prims().settings().pour_hold_s,
              0.0041);
  EXPECT_THROW((void)prims().bulk_pour(from, 85, 0.5), granular::UsageError);
  EXPECT_THROW((void)prims().bulk_pour(from, 50, 0.05), granular::UsageError);
}

TEST(Primitives, ShakeOscillatesAroundTheBaseTilt) {
  const JointsDeg from = prims().home_joints();
  ShakeParams p;
  p.amplitude_deg = 2;
  p.frequency_hz = 3;
  p.count = 4;
  p.base_tilt_deg = 25;
  const JointTrajectory t = prims().shake(from, p);
  expect_safe(t, from);
  std::size_t start = 0, end = 0;
  for (const auto& m : t.marks()) {
    if (m.name == "shaking") start = m.index;
    if (m.name == "shaken") end = m.index;
  }
  ASSERT_GT(end, start);
  EXPECT_NEAR(static_cast<double>(end - start) * 0.004, p.count / p.frequency_hz, 0.0041);
  double lo = 1e9, hi = -1e9;
  int crossings = 0;
  double prev = 0;
  for (std::size_t k = start; k <= end; ++k) {
    // At the ends of the envelope the tilt is the base tilt to rounding (1e-14 deg): that
    // is no crossing.
    double d = tilt_deg(prims().scoop_in_source(t.samples()[k])) - p.base_tilt_deg;
    if (std::abs(d) < 1e-9) d = 0.0;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    if (k > start && prev < 0 && d >= 0) ++crossings;
    prev = d;
  }
  EXPECT_NEAR(hi, p.amplitude_deg, 0.05);
  EXPECT_NEAR(lo, -p.amplitude_deg, 0.05);
  EXPECT_GE(crossings, p.count - 1);
  EXPECT_LE(crossings, p.count);
  EXPECT_LT(level_error_deg(prims().scoop_in_source(t.back())), 1e-3);
}

TEST(Primitives, TransferEmptiesPastVerticalOverTheTarget) {
  const JointsDeg from = prims().home_joints();
  const JointTrajectory t = prims().transfer_and_empty(from);
  EXPECT_LT(max_joint_distance_deg(t.front(), from), 1e-9);
  double max_tilt = 0;
  const Eigen::Vector3d target = prims().cell().target.floor_centre_in_base_mm;
  for (const auto& q : t.samples()) {
    const Eigen::Isometry3d s = prims().robot().scoop_pose_in_base(q);
    const double tilt =
        granular::rad_to_deg(std::acos(std::clamp(s.linear().col(2).z(), -1.0, 1.0)));
    if (tilt > max_tilt && tilt > 5) {
      max_tilt = tilt;
      EXPECT_LT((s.translation() - target).head<2>().norm(), 1e-6);
    }
  }
  EXPECT_NEAR(max_tilt, prims().settings().empty_tilt_deg, 0.05);
  EXPECT_GT(max_tilt, 90);
  EXPECT_NO_THROW(prims().planner().check(t));
}

TEST(Primitives, LevelAndHoldStandsStill) {
  const JointsDeg tilted = prims().bulk_pour(prims().home_joints(), 40, 0.5).samples()[0];
  const JointTrajectory t = prims().level_and_hold(tilted, 0.5);
  EXPECT_LT(level_error_deg(prims().scoop_in_source(t.back())), 1e-6);
  std::size_t level = 0;
  for (const auto& m : t.marks())
    if (m.name == "level") level = m.index;
  for (std::size_t k = level; k < t.size(); ++k) EXPECT_EQ(t.samples()[k], t.back());
  EXPECT_NEAR(static_cast<double>(t.size() - 1 - level) * 0.004, 0.5, 0.0041);
}

TEST(PrimitiveSettings, BadValuesNameTheKey) {
  const auto dir = std::filesystem::temp_directory_path() / "granular_motion_settings_test";
  std::filesystem::create_directories(dir);
  std::ifstream in(default_motion_data_dir() / "primitives.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto pos = text.find("hover_height_mm: 45");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 19, "hover_height_mm: -4");
  std::ofstream(dir / "primitives.yaml") << text;
  try {
    (void)PrimitiveSettings::load(dir / "primitives.yaml");
    FAIL() << "accepted a negative hover height";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("hover_height_mm"), std::string::npos);
  }
  EXPECT_THROW((void)PrimitiveSettings::load(dir / "missing.yaml"), granular::UsageError);
}

TEST(Primitives, StrokesTakeTheConfiguredDurationUnlessOneIsGiven) {
  // data/primitives.yaml names how long a replayed scoop and scrape take; a caller's own
  // duration wins. The stroke is the part between its ":stroke" and ":lifted" marks.
  auto stroke_s = [](const JointTrajectory& t, const std::string& prefix) {
    std::size_t from = 0, to = 0;
    for (const auto& m : t.marks()) {
      if (m.name == prefix + ":stroke") from = m.index;
      if (m.name == prefix + ":lifted") to = m.index;
    }
    return static_cast<double>(to - from) * 0.004;
  };
  const auto& s = prims().settings();
  ASSERT_GT(s.scoop_duration_s, 0.0);
  ASSERT_GT(s.scrape_duration_s, 0.0);
  const JointsDeg from = prims().approach(prims().home_joints()).back();
  const auto& demo = prims().scoop_demo();
  EXPECT_NEAR(stroke_s(prims().scoop(from, demo.demo_start_mm(), demo.demo_end_mm(), 25), "scoop"),
              s.scoop_duration_s, 0.0081);
  EXPECT_NEAR(
      stroke_s(prims().scoop(from, demo.demo_start_mm(), demo.demo_end_mm(), 25, 5.0), "scoop"),
      5.0, 0.0081);
  EXPECT_NEAR(stroke_s(prims().scrape(from, {20, 8}, {-6, 2}, 45), "scrape"), s.scrape_duration_s,
              0.0081);
}
