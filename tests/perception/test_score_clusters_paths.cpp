// Distribution score, k-means clusters and tool paths on generated scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "granular/common/errors.hpp"
#include "granular/perception/analysis.hpp"
#include "scene.hpp"

namespace gp = granular::perception;
using gp::testing::calibration_of;
using gp::testing::Scene;
using gp::testing::Shape;
using Kind = Shape::Kind;

namespace {

gp::Analysis analyse_scene(const Scene& scene, double mass_mg) {
  return gp::analyse(scene.render(), mass_mg, 1.5, calibration_of(scene));
}

}  // namespace

TEST(Score, RisesMonotonicallyAsTheSameMassGathersIntoASmallerPatch) {
  double previous = -1.0;
  for (const double radius_mm : {31.0, 25.0, 20.0, 16.0, 12.0}) {
    Scene scene;
    scene.shapes = {{Kind::disk, {4, -3}, radius_mm, {}, 0.5}};
    const auto a = analyse_scene(scene, 1000.0);
    std::printf("1000 mg in a %4.1f mm disk: score %.2f\n", radius_mm, a.score.score);
    EXPECT_GT(a.score.score, previous + 0.1) << radius_mm;
    EXPECT_GE(a.score.score, 0.0);
    EXPECT_LT(a.score.score, 10.0);
    previous = a.score.score;
  }
}

TEST(Score, RisesWithMassForTheSameImageAndIsZeroWhenEmpty) {
  Scene scene;
  scene.shapes = {{Kind::disk, {0, 0}, 20.0, {}, 0.5}};
  const cv::Mat image = scene.render();
  double previous = -1.0;
  for (const double mass : {500.0, 1000.0, 2000.0, 3000.0}) {
    const auto a = gp::analyse(image, mass, 1.5, calibration_of(scene));
    EXPECT_GT(a.score.score, previous) << mass;
    previous = a.score.score;
  }
  Scene empty;
  EXPECT_EQ(analyse_scene(empty, 0.0).score.score, 0.0);
}

TEST(Score, MatchesTheDocumentedFigureForAnEvenLayer) {
  // 1000 mg evenly over the whole floor: h = 1000 / (1.5 * 3318) = 0.201 mm, so
  // score = 10 * (1 - exp(-0.201)) = 1.82 (the footprint disk lies fully on the floor).
  Scene scene;
  scene.shapes = {{Kind::disk, {0, 0}, 40.0, {}, 0.2}};
  const auto a = analyse_scene(scene, 1000.0);
  EXPECT_NEAR(a.score.score, 1.82, 0.08);
}

TEST(Clusters, TwoSeparatePatchesGiveTwoClustersAtTheirCentres) {
  Scene scene;
  scene.shapes = {{Kind::disk, {-13, 8}, 9.0, {}, 0.6}, {Kind::disk, {14, -10}, 6.0, {}, 0.6}};
  const auto a = analyse_scene(scene, 1200.0);
  ASSERT_EQ(a.clustering.clusters.size(), 2U);
  const auto& big = a.clustering.clusters[0];
  const auto& small = a.clustering.clusters[1];
  EXPECT_LT(cv::norm(big.centroid_mm - cv::Point2d(-13, 8)), 1.0);
  EXPECT_LT(cv::norm(small.centroid_mm - cv::Point2d(14, -10)), 1.0);
  EXPECT_NEAR(big.mass_mg / small.mass_mg, 81.0 / 36.0, 0.15);
  EXPECT_NEAR(big.mass_mg + small.mass_mg, 1200.0, 0.5);
  EXPECT_LT(cv::norm(a.main_centroid_mm - cv::Point2d(-13, 8)), 1.0);
  EXPECT_GE(big.contour_mm.size(), 8U);
  for (const auto& p : big.contour_mm) EXPECT_NEAR(cv::norm(p - cv::Point2d(-13, 8)), 9.0, 0.6);
}

TEST(Clusters, FixedClusterCountIsHonoured) {
  Scene scene;
  scene.shapes = {{Kind::rectangle, {0, 0}, 0, {20, 4}, 0.5}};
  gp::AnalysisOptions options;
  options.clustering.clusters = 3;
  const auto a = gp::analyse(scene.render(), 1000.0, 1.5, calibration_of(scene), options);
  EXPECT_EQ(a.clustering.clusters.size(), 3U);
}

TEST(Paths, ScoopRunsFromTheMainCentroidToTheNearestWallPoint) {
  Scene scene;
  scene.shapes = {{Kind::disk, {-6, 8}, 7.0, {}, 0.8}};
  const auto a = analyse_scene(scene, 500.0);
  const auto& p = a.paths;
  EXPECT_NEAR(p.usable_radius_mm, 32.5 - 3.0 - 9.0, 0.05);
  EXPECT_NEAR(cv::norm(p.wall_point_mm), p.usable_radius_mm, 1e-9);
  // The nearest wall point lies on the ray through the centroid.
  const cv::Point2d dir = a.main_centroid_mm * (1.0 / cv::norm(a.main_centroid_mm));
  EXPECT_LT(cv::norm(p.wall_point_mm - dir * p.usable_radius_mm), 1e-9);
  EXPECT_LT(cv::norm(p.scoop.from_mm - a.main_centroid_mm), 1e-9);
  EXPECT_EQ(p.scoop.to_mm, p.wall_point_mm);
}

TEST(Paths, ScoopIsLengthenedWhenTheCentroidIsAtTheWall) {
  Scene scene;
  scene.shapes = {{Kind::disk, {0, -27}, 4.0, {}, 1.0}};
  const auto a = analyse_scene(scene, 100.0);
  EXPECT_NEAR(a.paths.scoop.length_mm(), 10.0, 1e-6);
  EXPECT_LE(cv::norm(a.paths.scoop.from_mm), a.paths.usable_radius_mm + 1e-9);
}

TEST(Paths, StrokesStayOnTheUsableFloorAndGatherMostMassFirst) {
  Scene scene;
  scene.shapes = {{Kind::disk, {-14, 10}, 9.0, {}, 0.3},
                  {Kind::disk, {12, -12}, 10.0, {}, 0.3},
                  {Kind::rectangle, {0, 2}, 0, {22, 3}, 0.3},
                  {Kind::disk, {-25, -12}, 5.0, {}, 0.3}};
  const double mass = 1500.0;
  const auto a = analyse_scene(scene, mass);
  const auto& p = a.paths;
  ASSERT_FALSE(p.strokes.empty());
  EXPECT_LE(static_cast<int>(p.strokes.size()), 8);
  double previous = 1e18;
  for (const auto& s : p.strokes) {
    EXPECT_LE(cv::norm(s.path.from_mm),
              p.stroke_start_radius_mm + 1e-9);  // reaches toward the wall
    EXPECT_LE(cv::norm(s.path.to_mm), p.usable_radius_mm + 1e-9);
    EXPECT_EQ(s.path.to_mm, p.wall_point_mm);
    EXPECT_GE(s.path.length_mm(), 5.0);
    EXPECT_LE(s.gathered_mg, previous);
    EXPECT_GE(s.gathered_mg, 0.03 * mass);
    previous = s.gathered_mg;
  }
  EXPECT_LE(cv::norm(p.scoop.from_mm), p.usable_radius_mm + 1e-9);
  // Material left out of every band: strokes continue until the next would gain < 3 %.
  EXPECT_GT(p.strokes_gathered_mg, 0.5 * mass);
  EXPECT_LE(p.strokes_gathered_mg, mass + 1e-6);
  std::printf("%zu strokes gather %.0f of %.0f mg\n", p.strokes.size(), p.strokes_gathered_mg,
              mass);
}

TEST(Paths, WiderMarginShrinksTheUsableFloor) {
  Scene scene;
  scene.shapes = {{Kind::disk, {10, 10}, 8.0, {}, 0.5}};
  gp::AnalysisOptions options;
  options.paths.wall_margin_mm = 8.0;
  const auto a = gp::analyse(scene.render(), 500.0, 1.5, calibration_of(scene), options);
  EXPECT_NEAR(a.paths.usable_radius_mm, 32.5 - 8.0 - 9.0, 0.05);
  options.paths.wall_margin_mm = 30.0;
  EXPECT_THROW(gp::analyse(scene.render(), 500.0, 1.5, calibration_of(scene), options),
               granular::UsageError);
}

namespace {

// A plough in the plane: every stroke moves the mass its band (the scoop's width about the
// segment) covers to its end point.
double gathered_near(const gp::MassMap& map, const gp::Calibration& cal,
                     const std::vector<gp::Stroke>& strokes, cv::Point2d pile, double within_mm) {
  std::vector<std::pair<cv::Point2d, double>> grains;
  for (int r = 0; r < map.mass_mg.rows; r += 2)
    for (int c = 0; c < map.mass_mg.cols; c += 2) {
      double m = 0.0;
      for (int dr = 0; dr < 2 && r + dr < map.mass_mg.rows; ++dr)
        for (int dc = 0; dc < 2 && c + dc < map.mass_mg.cols; ++dc)
          m += map.mass_mg.at<float>(r + dr, c + dc);
      if (m > 0.0) grains.push_back({cal.to_mm({c + 0.5, r + 0.5}), m});
    }
  for (const auto& s : strokes) {
    const cv::Point2d d = s.path.to_mm - s.path.from_mm;
    for (auto& [p, m] : grains) {
      const double t = std::clamp((p - s.path.from_mm).dot(d) / d.dot(d), 0.0, 1.0);
      if (cv::norm(p - (s.path.from_mm + t * d)) <= 9.0) p = s.path.to_mm;
    }
  }
  double near = 0.0;
  for (const auto& [p, m] : grains)
    if (cv::norm(p - pile) <= within_mm) near += m;
  return near / map.total_mass_mg;
}

}  // namespace

TEST(GatheringStrokes, AThinLayerGathersOntoThePilePointFarSideFirst) {
  Scene scene;
  scene.shapes = {{Kind::disk, {0, 0}, 40.0, {}, 0.2}};  // 1000 mg evenly: 0.2 mm
  const auto a = analyse_scene(scene, 1000.0);
  const cv::Point2d pile{0.0, -20.0};
  const auto strokes = gp::plan_gathering(a.mass_map, a.calibration, pile);
  ASSERT_GE(strokes.size(), 4u);
  double previous_from_pile = 1e9, gathered = 0.0;
  for (const auto& s : strokes) {
    EXPECT_NEAR(cv::norm(s.path.to_mm - pile), 0.0, 1e-9);  // every stroke ends at the pile
    const double from_pile = cv::norm(s.path.from_mm - pile);
    EXPECT_LE(from_pile, previous_from_pile + 1e-6);  // the far side first, then inward
    previous_from_pile = from_pile;
    EXPECT_GT(s.gathered_mg, 0.0);
    gathered += s.gathered_mg;
  }
  // The first stroke starts opposite the pile point.
  EXPECT_LT(std::abs(strokes.front().path.from_mm.x), 1.0);
  EXPECT_GT(strokes.front().path.from_mm.y, 25.0);
  // The plough moves most of the layer onto the pile point; the first stroke alone does not.
  const double all = gathered_near(a.mass_map, a.calibration, strokes, pile, 3.0);
  const double first = gathered_near(a.mass_map, a.calibration, {strokes.front()}, pile, 3.0);
  std::printf("%zu strokes gather %.0f %% (the first alone %.0f %%)\n", strokes.size(), 100 * all,
              100 * first);
  EXPECT_GT(all, 0.8);
  EXPECT_LT(first, 0.5);
  EXPECT_NEAR(gathered, all * a.mass_map.total_mass_mg, 0.1 * a.mass_map.total_mass_mg);
}

TEST(GatheringStrokes, ALaterStrokeNeverSweepsAcrossThePile) {
  // Material only on one side: the strokes that would cross nothing are left out, and no
  // stroke starts inside the band another has already gathered onto the pile.
  Scene scene;
  scene.shapes = {{Kind::rectangle, {-15, 5}, 0, {8, 8}, 0.4}};
  const auto a = analyse_scene(scene, 300.0);
  const cv::Point2d pile{20.0, 0.0};
  const auto strokes = gp::plan_gathering(a.mass_map, a.calibration, pile);
  ASSERT_FALSE(strokes.empty());
  EXPECT_LE(strokes.size(), 3u);
  EXPECT_GT(gathered_near(a.mass_map, a.calibration, strokes, pile, 3.0), 0.8);
}

TEST(Score, RisesAsAPileFormsOnAThinLayer) {
  // 1200 mg: first an even 0.24 mm layer, then ever more of it in a pile by the wall (the
  // rest still a film). The covered fraction stays full throughout (coverage cannot tell a
  // pile from a film); the score, on the mass map of heights (the coverage law inverted, as
  // the supervisor's perception runs it), sees the pile grow.
  gp::AnalysisOptions options;
  options.mass_map.model = gp::MassModel::intensity_thickness;
  Scene layer;
  layer.shapes = {{Kind::disk, {0, 0}, 40.0, {}, 0.24}};
  const auto first = gp::analyse(layer.render(), 1200.0, 1.5, calibration_of(layer), options);
  double previous = first.score.score;
  for (const double pile_mg : {200.0, 400.0, 600.0}) {
    const double pile_h = pile_mg / (1.5 * CV_PI * 9.0 * 9.0);
    const double film_h = (1200.0 - pile_mg) / (1.5 * 3318.0);
    Scene s;
    s.shapes = {{Kind::disk, {18, 0}, 9.0, {}, pile_h + film_h},
                {Kind::disk, {0, 0}, 40.0, {}, film_h}};
    const auto a = gp::analyse(s.render(), 1200.0, 1.5, calibration_of(s), options);
    std::printf("pile of %.0f mg on a %.2f mm film: covered %.2f, score %.2f\n", pile_mg, film_h,
                a.covered_fraction, a.score.score);
    EXPECT_GT(a.covered_fraction, 0.9);
    EXPECT_GT(a.score.score, previous + 0.3) << pile_mg;
    previous = a.score.score;
  }
}
