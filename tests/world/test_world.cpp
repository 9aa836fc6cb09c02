#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "granular/world/scripted_tool.hpp"
#include "granular/world/world.hpp"

namespace gw = granular::world;
using namespace std::chrono_literals;

namespace {

gw::WorldConfig cell(double mass_mg, gw::InitialLayout layout = gw::InitialLayout::even_layer) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = mass_mg;
  c.initial_layout = layout;
  return c;
}

Eigen::Isometry3d parked(const gw::WorldConfig& c) {
  return gw::scoop_pose_with_lip_at(c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60), 0,
                                    0, c.scoop);
}

double sum_mg(const gw::World& w) {
  return w.mass_in_source_mg() + w.mass_in_scoop_mg() + w.mass_in_target_mg() + w.mass_lost_mg();
}

// A random action sequence: random moves of the scoop in and around the source container
// (into the material, steep, level, upside down), over the target and the floor, with
// random vibration; the world gets nothing but the poses and the drive.
void random_actions(gw::World& w, const gw::WorldConfig& c, std::uint64_t seed, int moves) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  gw::ScriptedTool tool(w, parked(c));
  for (int i = 0; i < moves; ++i) {
    const double r = u(rng);
    Eigen::Vector3d lip;
    if (r < 0.6) {
      lip = c.source.floor_centre_in_base_mm +
            Eigen::Vector3d(60 * u(rng) - 30, 60 * u(rng) - 30, 3.0 * u(rng) - 0.5);
    } else if (r < 0.8) {
      lip = c.target.floor_centre_in_base_mm +
            Eigen::Vector3d(40 * u(rng) - 20, 40 * u(rng) - 20, 50);
    } else {
      lip = Eigen::Vector3d(250 + 200 * u(rng), -100 + 200 * u(rng), 150);
    }
    const double tilt = u(rng) < 0.3 ? 120 * u(rng) - 10 : 40 * u(rng);
    const double drive = u(rng) < 0.3 ? u(rng) : 0.0;
    tool.move_to(gw::scoop_pose_with_lip_at(lip, 360 * u(rng), tilt, c.scoop), 0.05 + 1.0 * u(rng),
                 drive);
  }
}

}  // namespace

TEST(World, MassIsConservedExactlyOverRandomActions) {
  for (auto layout : {gw::InitialLayout::even_layer, gw::InitialLayout::spread_piles,
                      gw::InitialLayout::random}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const auto c = cell(2500.0, layout);
      gw::World w(c, seed);
      const auto initial = w.total_quanta();
      EXPECT_NEAR(w.initial_mass_mg(), 2500.0, 1e-9);
      random_actions(w, c, seed * 17, 40);
      EXPECT_EQ(w.total_quanta(), initial);
      EXPECT_NEAR(sum_mg(w), w.initial_mass_mg(), 1e-9);
    }
  }
}

TEST(World, SomethingHappensInTheRandomActions) {
  // Guards the conservation test against a world that never moves anything.
  const auto c = cell(3000.0);
  gw::World w(c, 5);
  random_actions(w, c, 99, 60);
  EXPECT_LT(w.mass_in_source_mg(), 3000.0 - 1.0);
}

TEST(World, SameSeedSameRunDifferentSeedDifferentRun) {
  const auto c = cell(3000.0, gw::InitialLayout::random);
  gw::World a(c, 42), b(c, 42), other(c, 43);
  random_actions(a, c, 7, 30);
  random_actions(b, c, 7, 30);
  random_actions(other, c, 7, 30);
  EXPECT_EQ(a.mass_in_scoop_mg(), b.mass_in_scoop_mg());
  EXPECT_EQ(a.mass_in_target_mg(), b.mass_in_target_mg());
  EXPECT_EQ(a.mass_lost_mg(), b.mass_lost_mg());
  for (int i = 0; i < a.height_field().cells_per_side() * a.height_field().cells_per_side(); ++i)
    ASSERT_EQ(a.height_field().quanta(i), b.height_field().quanta(i));
  EXPECT_EQ(a.scale_adc_counts(100s), b.scale_adc_counts(100s));
  EXPECT_NE(a.mass_in_source_mg(), other.mass_in_source_mg());
}

TEST(World, ReadingTheSensorsDoesNotChangeThePhysics) {
  // The world reacts to poses and drive only: sampling the scale or the camera more or
  // less often must not change where the material goes.
  const auto c = cell(3000.0);
  gw::World quiet(c, 3), observed(c, 3);
  for (auto* w : {&quiet, &observed}) {
    gw::ScriptedTool tool(*w, parked(c));
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    if (w == &observed)
      for (int i = 0; i < 20; ++i) (void)w->render_camera_bgr(std::chrono::milliseconds(i));
    gw::pour_into_target(tool, c, 40.0, 300.0);
  }
  EXPECT_GT(quiet.mass_in_target_mg(), 1.0);
  EXPECT_EQ(quiet.mass_in_target_mg(), observed.mass_in_target_mg());
  EXPECT_EQ(quiet.mass_in_scoop_mg(), observed.mass_in_scoop_mg());
}

TEST(World, RejectsBadInputs) {
  const auto c = cell(1000.0);
  gw::World w(c, 1);
  const auto p = parked(c);
  w.step(10ms, p, 0.0);
  EXPECT_THROW(w.step(5ms, p, 0.0), std::invalid_argument);
  EXPECT_THROW(w.step(20ms, p, 1.5), std::invalid_argument);
  EXPECT_THROW(w.step(20ms, p, std::nan("")), std::invalid_argument);
  Eigen::Isometry3d bad = p;
  bad.translation().x() = std::nan("");
  EXPECT_THROW(w.step(20ms, bad, 0.0), std::invalid_argument);
  auto wrong = c;
  wrong.initial_mass_mg = -1;
  EXPECT_THROW(gw::World(wrong, 1), std::invalid_argument);
}

TEST(World, ScoopingFromMoreMaterialScoopsMore) {
  const auto c1 = cell(1000.0), c3 = cell(3000.0);
  gw::World w1(c1, 1), w3(c3, 1);
  for (auto [w, c] : {std::pair{&w1, &c1}, std::pair{&w3, &c3}}) {
    gw::ScriptedTool tool(*w, parked(*c));
    gw::scoop_stroke(tool, *c, {0.5, 0.0}, {30.5, 0.0});
  }
  EXPECT_GT(w1.mass_in_scoop_mg(), 1.0);
  EXPECT_GT(w3.mass_in_scoop_mg(), 5.0 * w1.mass_in_scoop_mg());
  // Only what was lifted left the source; the scale's container lost exactly that.
  EXPECT_NEAR(w3.mass_in_source_mg() + w3.mass_in_scoop_mg(), 3000.0, 1e-9);
}

TEST(World, PloughStrokeLeavesAPileAtTheEndAndScoopsNothing) {
  const auto c = cell(1500.0);
  gw::World w(c, 2);
  gw::ScriptedTool tool(w, parked(c));
  const double before = w.height_field().height_at_mm(22.0, 0.0);
  gw::pile_stroke(tool, c, {-20.0, 0.0}, {20.0, 0.0});
  tool.hold(0.5);
  EXPECT_EQ(w.mass_in_scoop_mg(), 0.0);
  EXPECT_GT(w.height_field().height_at_mm(21.5, 0.0), 3.0 * before);  // the pile ahead of the end
  EXPECT_LT(w.height_field().height_at_mm(0.0, 0.0), before);         // the swept path
  EXPECT_NEAR(w.mass_in_source_mg(), 1500.0, 1e-9);
}

TEST(World, PouredMaterialLandsUnderTheLip) {
  const auto c = cell(8000.0);
  // Over the target: into the target.
  {
    gw::World w(c, 4);
    gw::ScriptedTool tool(w, parked(c));
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    tool.move_to(gw::scoop_pose_with_lip_at(
                     c.target.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 55), 0, 0, c.scoop),
                 2.0);
    const double in_scoop = w.mass_in_scoop_mg();
    ASSERT_GT(in_scoop, 100.0);
    tool.tilt_to(110.0, 500.0);
    EXPECT_NEAR(w.mass_in_target_mg(), in_scoop, 1e-9);
    EXPECT_EQ(w.mass_lost_mg(), 0.0);
  }
  // Over the floor: lost, and reported.
  {
    gw::World w(c, 4);
    gw::ScriptedTool tool(w, parked(c));
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    tool.move_to(gw::scoop_pose_with_lip_at({250, -150, 150}, 0, 0, c.scoop), 1.0);
    const double in_scoop = w.mass_in_scoop_mg();
    tool.tilt_to(110.0, 500.0);
    EXPECT_NEAR(w.mass_lost_mg(), in_scoop, 1e-9);
    EXPECT_EQ(w.mass_in_target_mg(), 0.0);
  }
  // Back over the source: back into the source (the scale sees it).
  {
    gw::World w(c, 4);
    gw::ScriptedTool tool(w, parked(c));
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    tool.tilt_to(110.0, 500.0);
    EXPECT_NEAR(w.mass_in_source_mg(), 8000.0, 1e-9);
  }
}

TEST(World, BelowOnsetNothingFarAboveAll) {
  const auto c = cell(8000.0);
  gw::World low(c, 6), high(c, 6);
  for (auto [w, tilt] : {std::pair{&low, 12.0}, std::pair{&high, 88.0}}) {
    gw::ScriptedTool tool(*w, parked(c));
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    const double in_scoop = w->mass_in_scoop_mg();
    ASSERT_GT(in_scoop, 100.0);
    gw::pour_into_target(tool, c, tilt, 300.0, 1.0);
    if (tilt < 20) {
      EXPECT_EQ(w->mass_in_target_mg(), 0.0);
    } else {
      EXPECT_NEAR(w->mass_in_target_mg(), in_scoop, 1e-9);
    }
  }
}

TEST(World, VibrationLevelConsolidatesTiltedReleasesFinely) {
  const auto c = cell(3000.0);
  gw::World w(c, 8);
  gw::ScriptedTool tool(w, parked(c));
  gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
  const double in_scoop = w.mass_in_scoop_mg();
  ASSERT_GT(in_scoop, 50.0);
  // Level + vibration: consolidation, no loss.
  tool.hold(2.0, 1.0);
  EXPECT_EQ(w.mass_in_scoop_mg(), in_scoop);
  EXPECT_GT(w.scoop_contents().consolidation(), 0.5);
  // Tilt a little below the onset: nothing without vibration ...
  const double onset = w.scoop_contents().onset_deg(0.0);
  tool.move_to(gw::scoop_pose_with_lip_at(
                   c.target.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 55), 0, 0, c.scoop),
               2.0);
  tool.tilt_to(onset - 4.0, 200.0);
  tool.hold(1.0);
  EXPECT_EQ(w.mass_in_scoop_mg(), in_scoop);
  // ... a small release with it (fine tuning), in grains.
  tool.hold(0.2, 1.0);
  const double released = in_scoop - w.mass_in_scoop_mg();
  EXPECT_GT(released, 0.0);
  EXPECT_LT(released, 0.1 * in_scoop);
  EXPECT_NEAR(w.mass_in_target_mg(), released, 1e-9);
}

TEST(World, CameraImageFollowsTheConvention) {
  const auto c = cell(2000.0, gw::InitialLayout::patches);
  gw::World w(c, 9);
  const cv::Mat img = w.render_camera_bgr(0ns);
  ASSERT_EQ(img.cols, 640);
  ASSERT_EQ(img.rows, 480);
  ASSERT_EQ(img.type(), CV_8UC3);
  // The same image for the same time (seeded noise).
  EXPECT_EQ(cv::norm(img, w.render_camera_bgr(0ns), cv::NORM_INF), 0.0);
  // Table outside the rim, a light rim, material brighter than bare floor.
  const auto& f = w.height_field();
  int thick = -1, bare = -1;
  for (int i = 0; i < f.cells_per_side() * f.cells_per_side(); ++i) {
    const int ix = i % f.cells_per_side(), iy = i / f.cells_per_side();
    if (std::hypot(f.cell_x_mm(ix), f.cell_y_mm(iy)) > 28.0) continue;  // away from the rim
    if (thick < 0 || f.height_mm(i) > f.height_mm(thick)) thick = i;
    if (bare < 0 || f.height_mm(i) < f.height_mm(bare)) bare = i;
  }
  ASSERT_GT(f.height_mm(thick), 1.0);
  ASSERT_LT(f.height_mm(bare), 0.05);
  auto pixel = [&](int idx) {
    const double x = f.cell_x_mm(idx % f.cells_per_side()),
                 y = f.cell_y_mm(idx / f.cells_per_side());
    return img.at<cv::Vec3b>(static_cast<int>(240 - y / 0.1625),
                             static_cast<int>(320 + x / 0.1625));
  };
  EXPECT_GT(pixel(thick)[2], pixel(bare)[2] + 80);
  EXPECT_LT(pixel(bare)[0], 85);
  const auto rim = img.at<cv::Vec3b>(240, 320 + 206);
  EXPECT_GT(rim[1], 120);
  EXPECT_TRUE(cv::imwrite(std::string(GRANULAR_BINARY_DIR) + "/world_camera_test.png", img));
}

TEST(World, ABladeDraggedFlushOnTheFloorGathersMostOfAThinDryLayer) {
  // The physics check of the blade: a scraper dragged flush along a flat floor through a
  // thin dry layer (1000 mg over the 65 mm floor: 0.2 mm, about one grain) leaves only a
  // film behind and carries the band's material to where it stops. A real scraper leaves a
  // grain-thin film and loses a little past its ends; the world's cut is max(film, lip
  // height - one grain), so flush it cuts to floor_film_mm.
  const auto c = cell(1000.0);
  gw::World w(c, 4);
  gw::ScriptedTool tool(w, parked(c));
  auto band_mean_mm = [&](const gw::HeightField& f) {
    double sum = 0.0;
    int n = 0;
    for (double x = -14.0; x <= 10.0; x += 0.5)
      for (double y = -6.0; y <= 6.0; y += 0.5, ++n) sum += f.height_at_mm(x, y);
    return sum / n;
  };
  const double before = band_mean_mm(w.height_field());
  gw::pile_stroke(tool, c, {-20.0, 0.0}, {18.0, 0.0});
  tool.hold(0.5);
  const double after = band_mean_mm(w.height_field());
  std::printf("band under the blade: %.3f mm before, %.3f mm after (film %.3f mm)\n", before, after,
              c.material.floor_film_mm);
  EXPECT_GT(before, 0.15);
  EXPECT_LT(after, 0.15 * before);  // most of the layer gathered, at most a film left
  EXPECT_GT(w.height_field().height_at_mm(19.0, 0.0), 3.0 * before);  // onto the pile
}
