// The seen scoop inputs from synthetic mass maps: a known pile under a known path, and a
// flat layer against a pile of the same mass.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/common/errors.hpp"
#include "granular/perception/scoop_inputs.hpp"

namespace gp = granular::perception;

namespace {

constexpr double kDensity = 1.5;  // mg/mm^3

gp::Calibration one_mm_pixels() {
  gp::Calibration c;
  c.centre_px = {40.0, 40.0};
  c.mm_per_px = 1.0;
  c.radius_px = 32.5;
  return c;
}

gp::MassMap empty_map() {
  gp::MassMap m;
  m.mass_mg = cv::Mat::zeros(81, 81, CV_32F);
  return m;
}

/// Adds `mass_mg` spread evenly over the square of pixels centred on (x, y) mm (container
/// frame) with side `side_px`.
void add_square(gp::MassMap& m, const gp::Calibration& c, cv::Point2d at_mm, int side_px,
                double mass_mg) {
  const cv::Point2d px = c.to_px(at_mm);
  const int u0 = static_cast<int>(std::lround(px.x)) - side_px / 2;
  const int v0 = static_cast<int>(std::lround(px.y)) - side_px / 2;
  const auto each = static_cast<float>(mass_mg / (side_px * side_px));
  for (int v = v0; v < v0 + side_px; ++v)
    for (int u = u0; u < u0 + side_px; ++u) m.mass_mg.at<float>(v, u) += each;
  m.total_mass_mg += mass_mg;
}

}  // namespace

TEST(ScoopInputs, KnownPileUnderThePathGivesItsMass) {
  const gp::Calibration c = one_mm_pixels();
  gp::MassMap m = empty_map();
  add_square(m, c, {5.0, 0.0}, 6, 300.0);   // the pile, under the band
  add_square(m, c, {5.0, 20.0}, 4, 100.0);  // off the band (12 mm beside the path's line)
  const gp::ScoopInputs in = gp::scoop_inputs(m, c, {0.0, 0.0}, {20.0, 0.0}, kDensity);
  EXPECT_NEAR(in.swept_mg, 300.0, 1e-3);
  // The pile spans x = 2..7 mm: six 1 mm slices of the band hold material.
  EXPECT_NEAR(in.path_in_material_mm, 6.0, 1e-9);
  // The lip's window (x in 0..4 mm) covers two of the pile's six columns: 100 mg over
  // 4 mm x 18 mm at 1.5 mg/mm^3.
  EXPECT_NEAR(in.lip_height_mm, 100.0 / (kDensity * 18.0 * 4.0), 1e-3);
}

TEST(ScoopInputs, PathAwayFromThePileSeesNothing) {
  const gp::Calibration c = one_mm_pixels();
  gp::MassMap m = empty_map();
  add_square(m, c, {-15.0, 0.0}, 6, 300.0);  // behind the path's start
  const gp::ScoopInputs in = gp::scoop_inputs(m, c, {0.0, 0.0}, {20.0, 0.0}, kDensity);
  EXPECT_DOUBLE_EQ(in.swept_mg, 0.0);
  EXPECT_DOUBLE_EQ(in.path_in_material_mm, 0.0);
  EXPECT_DOUBLE_EQ(in.lip_height_mm, 0.0);
}

TEST(ScoopInputs, FlatLayerAndPileOfTheSameMassDiffer) {
  const gp::Calibration c = one_mm_pixels();
  gp::MassMap layer = empty_map();
  add_square(layer, c, {0.0, 0.0}, 40, 800.0);  // 0.5 mg/mm^2 over 40 x 40 mm: 0.33 mm high
  gp::MassMap pile = empty_map();
  add_square(pile, c, {10.0, 0.0}, 10, 800.0);  // 8 mg/mm^2 over 10 x 10 mm: 5.3 mm high
  const cv::Point2d from{5.0, 0.0}, to{25.0, 0.0};
  const gp::ScoopInputs l = gp::scoop_inputs(layer, c, from, to, kDensity);
  const gp::ScoopInputs p = gp::scoop_inputs(pile, c, from, to, kDensity);
  // The whole pile lies in the band; of the layer only the band's strip inside it (the
  // band is 19 px wide in this pixel grid: 15 mm of path in the layer x 19 px x 0.5 mg).
  EXPECT_NEAR(p.swept_mg, 800.0, 1e-3);
  EXPECT_NEAR(l.swept_mg, 15.0 * 19.0 * 0.5, 1e-3);
  EXPECT_GT(p.lip_height_mm, 5.0 * l.lip_height_mm);
  EXPECT_LT(p.path_in_material_mm, l.path_in_material_mm);
}

TEST(ScoopInputs, RejectsABadDensity) {
  const gp::Calibration c = one_mm_pixels();
  const gp::MassMap m = empty_map();
  const cv::Point2d from{0.0, 0.0}, to{10.0, 0.0};
  EXPECT_THROW((void)gp::scoop_inputs(m, c, from, to, 0.0), granular::UsageError);
}
