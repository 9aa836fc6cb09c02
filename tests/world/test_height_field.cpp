#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granular/common/angles.hpp"
#include "granular/world/height_field.hpp"
#include "granular/world/initial_state.hpp"

namespace gw = granular::world;

TEST(HeightField, RejectsBadGeometry) {
  EXPECT_THROW(gw::HeightField(0.0, 0.5, 1.5, 32), std::invalid_argument);
  EXPECT_THROW(gw::HeightField(32.5, 0.0, 1.5, 32), std::invalid_argument);
  EXPECT_THROW(gw::HeightField(32.5, 0.5, -1, 32), std::invalid_argument);
  EXPECT_THROW(gw::HeightField(32.5, 0.5, 1.5, 95), std::invalid_argument);
}

TEST(HeightField, ColumnOfMaterialRelaxesToReposeAndConservesMass) {
  gw::HeightField f(32.5, 0.5, 1.5, 32.0);
  const int c = *f.cell_at(0.0, 0.0);
  const auto q = gw::to_quanta(500.0);
  f.add(c, q);
  EXPECT_GT(f.max_neighbour_slope(), 10.0);  // a 1333 mm column: far too steep
  f.relax();
  EXPECT_EQ(f.total_quanta(), q);
  const double tan_r = std::tan(granular::deg_to_rad_stepwise(32.0));
  EXPECT_LE(f.max_neighbour_slope(), tan_r + f.slope_tolerance());
  // It became a cone: the centre is the highest point, and it is about at the repose angle.
  EXPECT_NEAR(f.height_mm(c), f.max_height_mm(), 1e-9);
  const double r_mm = 4.0;
  const double edge_h = f.height_at_mm(r_mm, 0.0);
  EXPECT_GT((f.height_mm(c) - edge_h) / r_mm, 0.5 * tan_r);
}

TEST(HeightField, RandomDisturbancesNeverLeaveASlopeAboveRepose) {
  for (double repose : {25.0, 32.0, 45.0}) {
    gw::HeightField f(32.5, 0.5, 1.5, repose);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> pos(-30.0, 30.0), mass(0.0, 200.0);
    gw::MassQuanta added = 0;
    for (int i = 0; i < 30; ++i) {
      if (auto c = f.cell_at(pos(rng), pos(rng))) {
        const auto q = gw::to_quanta(mass(rng));
        f.add(*c, q);
        added += q;
      }
      if (auto c = f.cell_at(pos(rng), pos(rng))) added -= f.remove(*c, gw::to_quanta(mass(rng)));
      f.relax();
      const double tan_r = std::tan(granular::deg_to_rad_stepwise(repose));
      ASSERT_LE(f.max_neighbour_slope(), tan_r + f.slope_tolerance())
          << "repose " << repose << " step " << i;
      ASSERT_EQ(f.total_quanta(), added);
    }
  }
}

TEST(HeightField, WallHoldsMaterial) {
  gw::HeightField f(10.0, 0.5, 1.5, 32.0);
  const int c = *f.cell_at(9.4, 0.0);
  f.add(c, gw::to_quanta(100.0));
  f.relax();
  EXPECT_EQ(f.total_quanta(), gw::to_quanta(100.0));
  EXPECT_GT(f.height_at_mm(9.4, 0.0), f.height_at_mm(0.0, 0.0));
}

TEST(InitialState, ExactMassAndDeterministicForEveryLayout) {
  for (auto layout :
       {gw::InitialLayout::even_layer, gw::InitialLayout::patches, gw::InitialLayout::streaks,
        gw::InitialLayout::spread_piles, gw::InitialLayout::random}) {
    gw::HeightField a(32.5, 0.5, 1.5, 32.0), b(32.5, 0.5, 1.5, 32.0), c(32.5, 0.5, 1.5, 32.0);
    gw::generate_initial_state(a, layout, 1234.5, 11);
    gw::generate_initial_state(b, layout, 1234.5, 11);
    gw::generate_initial_state(c, layout, 1234.5, 12);
    EXPECT_EQ(a.total_quanta(), gw::to_quanta(1234.5));
    bool same = true, differs = false;
    for (int i = 0; i < a.cells_per_side() * a.cells_per_side(); ++i) {
      same = same && a.quanta(i) == b.quanta(i);
      differs = differs || a.quanta(i) != c.quanta(i);
    }
    EXPECT_TRUE(same) << gw::to_string(layout);
    EXPECT_TRUE(differs) << gw::to_string(layout);
    EXPECT_LE(a.max_neighbour_slope(),
              std::tan(granular::deg_to_rad_stepwise(32.0)) + a.slope_tolerance());
  }
  EXPECT_THROW(gw::parse_initial_layout("heap"), std::invalid_argument);
  EXPECT_EQ(gw::parse_initial_layout("streaks"), gw::InitialLayout::streaks);
}
