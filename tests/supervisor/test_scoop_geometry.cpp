// The floor geometry of pile building and scooping (scoop_geometry.hpp), on hand-worked
// cases: container frame, mm, centre at the origin.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/supervisor/scoop_geometry.hpp"

namespace gsv = granular::supervisor;

namespace {

constexpr double kEps = 1e-9;

void expect_point(const gsv::PointMm& p, double x_mm, double y_mm) {
  EXPECT_NEAR(p.x_mm, x_mm, kEps);
  EXPECT_NEAR(p.y_mm, y_mm, kEps);
}

}  // namespace

TEST(ScoopGeometry, GoldenAngleIsTheRoundedGoldenAngle) {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  EXPECT_NEAR(gsv::golden_angle_deg, 360.0 * (1.0 - 1.0 / phi), 5e-4);  // 137.5077...
  EXPECT_EQ(gsv::golden_angle_deg, 137.508);  // the value results at a seed depend on
  EXPECT_NEAR(gsv::golden_turn_deg(3), 412.524, kEps);
  EXPECT_EQ(gsv::golden_turn_deg(0), 0.0);
}

TEST(ScoopGeometry, DistanceIsEuclidean) {
  EXPECT_DOUBLE_EQ(gsv::distance_mm({0, 0}, {3, 4}), 5.0);
  EXPECT_DOUBLE_EQ(gsv::distance_mm({-1, 2}, {-1, 2}), 0.0);
}

TEST(ScoopGeometry, RotationTurnsBothEndsAboutTheCentre) {
  const gsv::ScoopPath p{{10, 0}, {20, 0}};
  const gsv::ScoopPath quarter = gsv::rotated_about_centre(p, 90.0);
  expect_point(quarter.start, 0, 10);
  expect_point(quarter.end, 0, 20);
  const gsv::ScoopPath half = gsv::rotated_about_centre({{3, 4}, {0, -5}}, 180.0);
  expect_point(half.start, -3, -4);
  expect_point(half.end, 0, 5);
}

TEST(ScoopGeometry, GoldenTurnsKeepTheRadiusAndSpreadAroundTheFloor) {
  const gsv::ScoopPath p{{10, 0}, {30, 0}};
  const gsv::ScoopPath first = gsv::golden_turn(p, 1);
  // cos(137.508 deg) = -0.73737..., sin = 0.67549...
  expect_point(first.end, 30 * std::cos(137.508 * M_PI / 180.0),
               30 * std::sin(137.508 * M_PI / 180.0));
  EXPECT_NEAR(first.end.x_mm, -22.1211, 1e-3);
  EXPECT_NEAR(first.end.y_mm, 20.2646, 1e-3);
  for (int k = 1; k <= 8; ++k) {
    const gsv::ScoopPath turned = gsv::golden_turn(p, k);
    EXPECT_NEAR(std::hypot(turned.end.x_mm, turned.end.y_mm), 30.0, kEps) << k;
    EXPECT_NEAR(gsv::distance_mm(turned.start, turned.end), 20.0, kEps) << k;
  }
  // Two turns: 275.016 deg, nearly a quarter turn clockwise of the start.
  const gsv::ScoopPath second = gsv::golden_turn(p, 2);
  EXPECT_NEAR(second.end.x_mm, 2.6230, 1e-3);
  EXPECT_NEAR(second.end.y_mm, -29.8851, 1e-3);
}

TEST(ScoopGeometry, RadialPathReachesTheSameEndStraightInAsLongAsThePath) {
  // A slanted path 14.14 mm long to (40, 0): the radial one starts 14.14 mm in from it.
  const gsv::ScoopPath slanted{{30, 10}, {40, 0}};
  const gsv::ScoopPath radial = gsv::radial_path(slanted, 10.0);
  expect_point(radial.end, 40, 0);
  expect_point(radial.start, 40 - std::sqrt(200.0), 0);
  // A short path is lengthened to the minimum.
  const gsv::ScoopPath lengthened = gsv::radial_path({{38, 0}, {40, 0}}, 10.0);
  expect_point(lengthened.start, 30, 0);
  // Longer than the radius: it starts at the centre.
  const gsv::ScoopPath whole = gsv::radial_path({{0, 30}, {0, -40}}, 10.0);
  expect_point(whole.start, 0, 0);
  expect_point(whole.end, 0, -40);
  // An end at the centre has no radial direction: the path itself.
  const gsv::ScoopPath at_centre = gsv::radial_path({{5, 5}, {0, 0}}, 10.0);
  expect_point(at_centre.start, 5, 5);
  EXPECT_TRUE(gsv::at_centre({0, 0}));
  EXPECT_FALSE(gsv::at_centre({0.001, 0}));
}

TEST(ScoopGeometry, SameBandWhenBothEndsAreStrictlyWithinTheirDistances) {
  const gsv::Stroke made{{0, 0}, {20, 0}};
  EXPECT_TRUE(gsv::same_band(gsv::Stroke{{3, 0}, {20, 3}}, made, 4.0));
  EXPECT_FALSE(gsv::same_band(gsv::Stroke{{3, 0}, {20, 5}}, made, 4.0));  // end 5 mm off
  EXPECT_FALSE(gsv::same_band(gsv::Stroke{{4, 0}, {20, 0}}, made, 4.0));  // exactly 4: not within
  const gsv::ScoopPath scooped{{0, 0}, {30, 0}};
  // Starts within 4, ends within 8 (3 mm and 7 mm off).
  EXPECT_TRUE(gsv::same_band(gsv::ScoopPath{{0, 3}, {30, 7}}, scooped, 4.0, 8.0));
  EXPECT_FALSE(gsv::same_band(gsv::ScoopPath{{0, 5}, {30, 0}}, scooped, 4.0, 8.0));
  EXPECT_FALSE(gsv::same_band(gsv::ScoopPath{{0, 0}, {30, 9}}, scooped, 4.0, 8.0));
  EXPECT_TRUE(gsv::ends_within({0, 0}, {0, 0}, {3, 4}, {6, 8}, 5.5, 10.5));
  EXPECT_FALSE(gsv::ends_within({0, 0}, {0, 0}, {3, 4}, {6, 8}, 5.5, 10.0));
}

TEST(ScoopGeometry, StrokesStopShortOfThePilePoint) {
  const gsv::Stroke s = gsv::stroke_toward({0, 0}, {10, 0}, 4.0);
  expect_point(s.from, 0, 0);
  expect_point(s.to, 6, 0);
  // Along a diagonal: 4 mm short of (30, 40) from the centre is (27.6, 36.8).
  expect_point(gsv::stroke_toward({0, 0}, {30, 40}, 4.0).to, 27.6, 36.8);
  // Closer than the shortfall: no stroke at all (it ends where it starts).
  expect_point(gsv::stroke_toward({1, 2}, {3, 2}, 4.0).to, 1, 2);
}

TEST(ScoopGeometry, ScoopPathsEndAtThePilePointAtLeastTheMinimumLong) {
  const gsv::ScoopPath far = gsv::scoop_path_to({{-20, 0}, {5, 5}}, {30, 0}, 10.0);
  expect_point(far.start, -20, 0);
  expect_point(far.end, 30, 0);
  // 2 mm long: starts 10 mm radially inward of the point instead.
  const gsv::ScoopPath near = gsv::scoop_path_to({{28, 0}, {5, 5}}, {30, 0}, 10.0);
  expect_point(near.start, 20, 0);
  expect_point(near.end, 30, 0);
  const gsv::ScoopPath up = gsv::scoop_path_to({{1, 36}, {0, 0}}, {0, 40}, 10.0);
  expect_point(up.start, 0, 30);
}

// A pile lying across the path's start: the approach moves the start back behind its foot,
// no further than the band needs; a layer already under the whole path keeps its start.
TEST(PileApproach, StartsBehindThePileFootAndNoFurther) {
  namespace sv = granular::supervisor;
  // Mass per mm of path along the x axis: a pile over x in [-6, 2] mm, 10 mg/mm.
  auto pile_mass = [](const sv::ScoopPath& p) -> std::optional<double> {
    const double lo = std::max(-6.0, std::min(p.start.x_mm, p.end.x_mm));
    const double hi = std::min(2.0, std::max(p.start.x_mm, p.end.x_mm));
    return 10.0 * std::max(0.0, hi - lo);
  };
  const sv::ScoopPath path{{0.0, 0.0}, {25.0, 0.0}};
  const sv::ScoopPath a = sv::pile_approach(path, pile_mass, 12.0, 2.0, 0.0);
  EXPECT_DOUBLE_EQ(a.start.x_mm, -6.0);  // the foot, reached in three 2 mm steps
  EXPECT_DOUBLE_EQ(a.end.x_mm, 25.0);
  // With no room behind (the floor circle through the end): the start stays.
  const sv::ScoopPath at_rim{{-24.0, 0.0}, {25.0, 0.0}};
  EXPECT_DOUBLE_EQ(sv::pile_approach(at_rim, pile_mass, 12.0, 2.0, 0.0).start.x_mm, -24.0);
  // A layer: every longer path takes more, but the slack takes the shortest near the most.
  auto layer = [](const sv::ScoopPath& p) -> std::optional<double> {
    return 0.1 * std::hypot(p.end.x_mm - p.start.x_mm, p.end.y_mm - p.start.y_mm);
  };
  EXPECT_DOUBLE_EQ(sv::pile_approach(path, layer, 12.0, 2.0, 0.5).start.x_mm, 0.0);
  // Without a mass map the path is as given.
  auto blind = [](const sv::ScoopPath&) -> std::optional<double> { return std::nullopt; };
  EXPECT_DOUBLE_EQ(sv::pile_approach(path, blind, 12.0, 2.0, 0.0).start.x_mm, 0.0);
}
