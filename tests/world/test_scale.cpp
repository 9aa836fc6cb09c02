#include <gtest/gtest.h>

#include <cmath>

#include "granular/world/scale_model.hpp"
#include "granular/world/scripted_tool.hpp"

namespace gw = granular::world;
using namespace std::chrono_literals;

TEST(ScaleModel, StepSettlesWithinTwoSeconds) {
  gw::ScaleConfig cfg;
  cfg.noise_sd_mg = 0.0;
  cfg.drift_sd_mg = 0.0;
  gw::ScaleModel s(cfg, 1, 1000.0);
  s.advance_to(1s);
  s.set_load_mg(1100.0);
  // Not settled after 0.3 s, within 2 % at 1.2 s, within 0.1 mg at 2 s and after.
  s.advance_to(1300ms);
  EXPECT_GT(std::abs(s.displacement_mg() - 1100.0), 10.0);
  s.advance_to(2200ms);
  EXPECT_LT(std::abs(s.displacement_mg() - 1100.0), 2.0);
  for (auto t = 3000ms; t <= 6000ms; t += 100ms) {
    s.advance_to(t);
    ASSERT_LT(std::abs(s.displacement_mg() - 1100.0), 0.1) << t.count();
  }
}

TEST(ScaleModel, CountsFollowGainAndOffsetWithTheConfiguredNoise) {
  gw::ScaleConfig cfg;
  cfg.drift_sd_mg = 0.0;
  gw::ScaleModel s(cfg, 2, 500.0);
  double sum = 0, sum2 = 0;
  const int n = 2000;
  for (int i = 1; i <= n; ++i) {
    const double mg = (s.sample_counts(std::chrono::milliseconds(i)) - cfg.offset_counts) /
                      cfg.gain_counts_per_mg;
    sum += mg;
    sum2 += mg * mg;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 500.0, 0.01);
  EXPECT_NEAR(sd, cfg.noise_sd_mg, 0.01);
}

TEST(ScaleModel, SaturatesAt24Bits) {
  gw::ScaleConfig cfg;
  gw::ScaleModel s(cfg, 3, 1e9);
  EXPECT_EQ(s.sample_counts(1ms), gw::ScaleModel::kAdcMax);
  gw::ScaleConfig bad;
  bad.damping_ratio = 0;
  EXPECT_THROW(gw::ScaleModel(bad, 1, 0.0), std::invalid_argument);
}

TEST(WorldScale, MeasuresTheSourceContainerOnly) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = 3000.0;
  gw::World w(c, 4);
  auto read_mg = [&](std::chrono::nanoseconds t) {
    double sum = 0;
    for (int i = 0; i < 100; ++i) sum += w.scale_adc_counts(t + std::chrono::milliseconds(i));
    return (sum / 100 - c.scale.offset_counts) / c.scale.gain_counts_per_mg -
           c.scale.container_mass_mg;
  };
  EXPECT_NEAR(read_mg(0ms), 3000.0, 0.2);
  gw::ScriptedTool tool(
      w, gw::scoop_pose_with_lip_at(c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60), 0,
                                    0, c.scoop));
  gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
  const double scooped = w.mass_in_scoop_mg();
  ASSERT_GT(scooped, 20.0);
  gw::pour_into_target(tool, c, 110.0, 500.0);
  tool.hold(3.0);
  EXPECT_NEAR(read_mg(tool.now()), 3000.0 - scooped, 0.3);
}

// A test weight (granular rig weight, for calibrating the board on the rig) weighs on the pan
// beside the container and is not material: the truth does not change.
TEST(WorldScale, ATestWeightWeighsOnThePanAndIsNoMaterial) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = 2000.0;
  gw::World w(c, 5);
  gw::ScriptedTool tool(
      w, gw::scoop_pose_with_lip_at(c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 80), 0,
                                    0, c.scoop));
  auto read_mg = [&] {
    double sum = 0;
    for (int i = 0; i < 100; ++i)
      sum += w.scale_adc_counts(tool.now() + std::chrono::milliseconds(i));
    return (sum / 100 - c.scale.offset_counts) / c.scale.gain_counts_per_mg -
           c.scale.container_mass_mg;
  };
  tool.hold(1.0);
  EXPECT_NEAR(read_mg(), 2000.0, 0.2);
  w.set_test_weight_mg(20000.0);
  tool.hold(4.0);
  EXPECT_NEAR(read_mg(), 22000.0, 0.3);
  EXPECT_NEAR(w.mass_in_source_mg(), 2000.0, 1e-6) << "a test weight is not material";
  w.set_test_weight_mg(0.0);
  tool.hold(4.0);
  EXPECT_NEAR(read_mg(), 2000.0, 0.3);
  w.set_test_weight_mg(-2000.0);  // a hand bears the material's weight
  tool.hold(4.0);
  EXPECT_NEAR(read_mg(), 0.0, 0.3);
  EXPECT_THROW(w.set_test_weight_mg(std::nan("")), std::invalid_argument);
}

TEST(WorldScale, FallingGrainsKickThePanAndMotionNearbyShakesIt) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = 8000.0;
  c.scale.noise_sd_mg = 0.0;
  c.scale.drift_sd_mg = 0.0;
  gw::World w(c, 5);
  const auto park = gw::scoop_pose_with_lip_at(
      c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60), 0, 0, c.scoop);
  gw::ScriptedTool tool(w, park);
  gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
  tool.move_to(park, 1.0);
  tool.hold(4.0);
  const double in_scoop = w.mass_in_scoop_mg();
  ASSERT_GT(in_scoop, 100.0);
  // Quiet: the pan sits at its load.
  const double before = w.scale().displacement_mg();
  EXPECT_NEAR(before, c.scale.container_mass_mg + w.mass_in_source_mg(), 0.05);
  // Dump it back from 60 mm: the impulses push the pan beyond the final load for a while.
  double peak = -1e9;
  const auto dump_end = tool.now() + 2s;
  tool.tilt_to(110.0, 1000.0);
  while (tool.now() < dump_end) {
    tool.hold(0.004);
    peak = std::max(peak, w.scale().displacement_mg());
  }
  const double final_load = c.scale.container_mass_mg + 8000.0;
  EXPECT_NEAR(w.mass_in_source_mg(), 8000.0, 1e-9);
  EXPECT_GT(peak, final_load + 1.0);
  tool.hold(3.0);
  EXPECT_NEAR(w.scale().displacement_mg(), final_load, 0.1);

  // Fast motion right over the pan disturbs the reading; the same pan at rest does not.
  auto spread = [&](bool move) {
    double lo = 1e12, hi = -1e12;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d d(move ? (i % 2 ? 30.0 : -30.0) : 0.0, 0, 0);
      tool.move_to(
          gw::scoop_pose_with_lip_at(
              c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60) + d, 0, 0, c.scoop),
          0.1);
      lo = std::min(lo, w.scale().displacement_mg());
      hi = std::max(hi, w.scale().displacement_mg());
    }
    return hi - lo;
  };
  tool.tilt_to(0.0, 1000.0);
  tool.hold(3.0);
  EXPECT_LT(spread(false), 0.01);
  EXPECT_GT(spread(true), 0.01);
}
