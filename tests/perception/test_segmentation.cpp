// Segmentation and mass map against generated images of known ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "granular/common/angles.hpp"
#include "granular/perception/analysis.hpp"
#include "scene.hpp"

namespace gp = granular::perception;
using gp::testing::calibration_of;
using gp::testing::Scene;
using gp::testing::Shape;
using Kind = Shape::Kind;

namespace {

// The same rendered scene analysed with uniform height and with intensity-to-thickness, and
// each one's mass-centroid error against the scene's truth.
struct BothModels {
  gp::Analysis uniform, intensity;
  double err_uniform = 0, err_intensity = 0;
};

BothModels analyse_with_both_models(const Scene& scene) {
  const auto cal = calibration_of(scene);
  const auto truth = scene.truth();
  const double mass = truth.volume_mm3 * 1.5;
  gp::AnalysisOptions intensity;
  intensity.mass_map.model = gp::MassModel::intensity_thickness;
  const cv::Mat image = scene.render();
  BothModels b;
  b.uniform = gp::analyse(image, mass, 1.5, cal, gp::AnalysisOptions{});
  b.intensity = gp::analyse(image, mass, 1.5, cal, intensity);
  EXPECT_NEAR(b.intensity.mass_map.total_mass_mg, mass, 1e-3 * mass);
  b.err_uniform = cv::norm(b.uniform.clustering.mass_centroid_mm - truth.centroid_mm);
  b.err_intensity = cv::norm(b.intensity.clustering.mass_centroid_mm - truth.centroid_mm);
  std::printf("mass centroid error: uniform height %.2f mm, intensity-to-thickness %.2f mm\n",
              b.err_uniform, b.err_intensity);
  return b;
}

struct Case {
  const char* name;
  std::vector<Shape> shapes;
  cv::Vec3d material_bgr{140, 180, 200};
};

std::vector<Case> cases() {
  return {
      {"one disk partly in the shadow", {{Kind::disk, {6, -8}, 12.0, {}, 1.0}}},
      {"two patches and a streak",
       {{Kind::disk, {-14, 10}, 7.0, {}, 0.6},
        {Kind::disk, {12, -12}, 9.0, {}, 1.2},
        {Kind::rectangle, {0, 2}, 0, {18, 2.5}, 0.3}}},
      {"even layer over the whole floor", {{Kind::disk, {0, 0}, 40.0, {}, 0.2}}},
      {"thin patch (0.1 mm, alpha 0.49) and a pile at the wall",
       {{Kind::disk, {-8, -6}, 10.0, {}, 0.1}, {Kind::disk, {22, 14}, 8.0, {}, 2.0}}},
      {"white salt-like material",
       {{Kind::disk, {-4, -9}, 11.0, {}, 0.8}, {Kind::disk, {15, 12}, 6.0, {}, 0.8}},
       {225, 225, 225}},
  };
}

}  // namespace

TEST(Segmentation, CoveredFractionWithinThreePercentOfTruth) {
  for (const auto& c : cases()) {
    Scene scene;
    scene.shapes = c.shapes;
    scene.material_bgr = c.material_bgr;
    const auto truth = scene.truth();
    const auto seg = gp::segment_material(scene.render(), calibration_of(scene));
    std::printf("%-55s truth %.4f measured %.4f\n", c.name, truth.covered_fraction,
                seg.covered_fraction());
    EXPECT_NEAR(seg.covered_fraction(), truth.covered_fraction, 0.03) << c.name;
  }
}

TEST(Segmentation, EmptyContainerWithShadowGradientGlareAndNoiseShowsNoMaterial) {
  Scene scene;
  scene.noise_sigma = 6.0;
  scene.gradient = 0.35;
  const auto seg = gp::segment_material(scene.render(), calibration_of(scene));
  EXPECT_LT(seg.covered_fraction(), 0.003);
}

TEST(Segmentation, MaskStaysOnTheFloor) {
  Scene scene;
  scene.shapes = {{Kind::disk, {0, 0}, 40.0, {}, 0.5}};
  const auto seg = gp::segment_material(scene.render(), calibration_of(scene));
  cv::Mat outside;
  cv::bitwise_and(seg.material_mask, ~seg.floor_mask, outside);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  EXPECT_GT(seg.covered_fraction(), 0.99);
}

TEST(MassMap, UniformHeightSpreadsTheScaleMassOverTheCoveredArea) {
  Scene scene;
  scene.shapes = {{Kind::disk, {5, 5}, 10.0, {}, 0.6}};
  const auto cal = calibration_of(scene);
  const auto seg = gp::segment_material(scene.render(), cal);
  const auto map = gp::build_mass_map(seg, cal, 1000.0, 1.5);
  EXPECT_NEAR(map.total_mass_mg, 1000.0, 0.01);
  const double true_area = granular::pi * 100.0;
  // The 3x3 smoothing widens a sharp edge by about a pixel: +3 % on a 10 mm disk.
  EXPECT_NEAR(map.covered_area_mm2, true_area, 0.05 * true_area);
  EXPECT_NEAR(map.uniform_height_mm, 1000.0 / (1.5 * map.covered_area_mm2), 1e-9);
  double lo = 0, hi = 0;
  cv::minMaxLoc(map.mass_mg, &lo, &hi, nullptr, nullptr, seg.material_mask);
  EXPECT_NEAR(lo, hi, 1e-6) << "uniform height: every covered pixel holds the same mass";
}

TEST(MassMap, IntensityModelPutsMoreMassWhereTheLayerLooksThicker) {
  // A thick disk (1 mm) beside a thin wide layer (0.05 mm): the true mass centroid lies
  // near the thick disk; uniform height pulls it toward the thin layer's area.
  Scene scene;
  scene.shapes = {{Kind::disk, {12, 0}, 6.0, {}, 1.0},
                  {Kind::rectangle, {-12, 0}, 0, {8, 8}, 0.05}};
  const auto both = analyse_with_both_models(scene);
  EXPECT_LT(both.err_intensity, both.err_uniform);
}

TEST(MassMap, APatchOnAThinLayerOverTheWholeFloorStillDrawsThePath) {
  // A thin layer (0.04 mm) over all the floor and a thick patch: no bare floor is in view to
  // fit the floor's brightness to, so the uniform-height map is flat and its centroid sits
  // at the centre (any wall point as good as another). The intensity model, against the
  // darkest part of the floor, still sees the patch as thicker: the path leads toward it.
  Scene scene;
  scene.shadow = false;
  scene.gradient = 0.1;
  const cv::Point2d patch{-10, 12};
  scene.shapes = {{Kind::rectangle, {0, 0}, 0, {40, 40}, 0.04}, {Kind::disk, patch, 7.0, {}, 1.0}};
  ASSERT_GT(scene.truth().covered_fraction, 0.999);
  const auto both = analyse_with_both_models(scene);
  EXPECT_GT(both.intensity.covered_fraction, 0.99) << "the thin layer is material";
  EXPECT_LT(both.err_intensity, 0.5 * both.err_uniform);
  const cv::Point2d wall = both.intensity.paths.wall_point_mm;
  const double angle_deg =
      std::acos(wall.dot(patch) / (cv::norm(wall) * cv::norm(patch))) * 180.0 / CV_PI;
  EXPECT_LT(angle_deg, 15.0) << "wall point (" << wall.x << ", " << wall.y << ") mm";
}

TEST(Centroid, MainAndMassCentroidWithinOneMillimetre) {
  for (const cv::Point2d centre : {cv::Point2d{8, -5}, cv::Point2d{-15, 12}, cv::Point2d{3, 18}}) {
    Scene scene;
    scene.shapes = {{Kind::disk, centre, 9.0, {}, 0.8}};
    const auto truth = scene.truth();
    const auto a = gp::analyse(scene.render(), truth.volume_mm3 * 1.5, 1.5, calibration_of(scene));
    EXPECT_LT(cv::norm(a.main_centroid_mm - centre), 1.0) << centre;
    EXPECT_LT(cv::norm(a.clustering.mass_centroid_mm - truth.centroid_mm), 1.0) << centre;
  }
  // Two equal-height patches: the mass centroid is their area-weighted mean.
  Scene scene;
  scene.shapes = {{Kind::disk, {-14, 6}, 8.0, {}, 0.7}, {Kind::disk, {13, -9}, 5.0, {}, 0.7}};
  const auto truth = scene.truth();
  const auto a = gp::analyse(scene.render(), truth.volume_mm3 * 1.5, 1.5, calibration_of(scene));
  EXPECT_LT(cv::norm(a.clustering.mass_centroid_mm - truth.centroid_mm), 1.0);
}
