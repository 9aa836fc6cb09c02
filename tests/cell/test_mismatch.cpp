// World mismatches on the in-process simulated cell: SimulatedCellOptions::mismatches change
// the world only; the host side (the cell config it is given, the board's commissioning)
// keeps the nominal cell.
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "common/pan_identification.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"
#include "granular/world/mismatch.hpp"

namespace gsv = granular::supervisor;
namespace gw = granular::world;
using granular::cell::SimulatedCell;

namespace {

gsv::SimulatedCellOptions options(std::vector<std::string> mismatches) {
  gsv::SimulatedCellOptions o;
  o.container_mg = 1500.0;
  o.seed = 4;
  o.mismatches = std::move(mismatches);
  return o;
}

gw::ScaleModel quiet_copy(const gw::ScaleModel& pan) {
  gw::ScaleConfig c = pan.config();
  c.noise_sd_mg = 0.0;
  c.drift_sd_mg = 0.0;
  return {c, 1, 12000.0};
}

std::string status_of(SimulatedCell& cell, const std::string& key) {
  for (const auto& [k, v] : cell.status())
    if (k == key) return v;
  return {};
}

}  // namespace

TEST(CellMismatch, TheBackendsListTheWorldsTable) {
  const gsv::CellBackends b = granular::cell::cell_backends();
  const auto table = gw::mismatches();
  ASSERT_EQ(b.mismatches.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(b.mismatches[i].name, table[i].name);
    EXPECT_EQ(b.mismatches[i].description, table[i].description);
  }
}

TEST(CellMismatch, NoneLeavesTheWorldAsTheCellDescribesIt) {
  SimulatedCell cell(gsv::builtin_simulated_cell(), options({}));
  EXPECT_TRUE(cell.mismatches().empty());
  EXPECT_EQ(status_of(cell, "world mismatches"), "");
  const gw::WorldConfig& w = cell.world().config();
  EXPECT_EQ(w.scale.natural_frequency_hz, 0.8);
  EXPECT_EQ(w.scale.damping_ratio, 0.8);
  EXPECT_EQ(w.scoop.floor_length_mm, cell.config().scooper.floor_length_mm);
  EXPECT_EQ(w.camera.exposure_gain, 1.0);
  const auto pan = cell.board_pan_calibration();
  EXPECT_NEAR(pan.natural_frequency_hz, 0.8, 1e-6);
  EXPECT_NEAR(pan.damping_ratio, 0.8, 1e-6);
}

TEST(CellMismatch, PanOffChangesTheWorldsPanNotTheBoardsCommissioning) {
  SimulatedCell nominal(gsv::builtin_simulated_cell(), options({}));
  SimulatedCell cell(gsv::builtin_simulated_cell(), options({"pan-off"}));
  EXPECT_EQ(cell.mismatches(), std::vector<std::string>{"pan-off"});
  // The world's pan responds 10 % slower ...
  const auto id_nominal = granular::testing::identify_pan(quiet_copy(nominal.world().scale()));
  const auto id_world = granular::testing::identify_pan(quiet_copy(cell.world().scale()));
  EXPECT_NEAR(id_world.natural_frequency_hz / id_nominal.natural_frequency_hz, 0.9, 0.01);
  EXPECT_NEAR(id_world.damping_ratio / id_nominal.damping_ratio, 0.9, 0.01);
  // ... while the board keeps the nominal identification.
  const auto board = cell.board_pan_calibration();
  EXPECT_NEAR(board.natural_frequency_hz, id_nominal.natural_frequency_hz, 0.01);
  EXPECT_NEAR(board.damping_ratio, id_nominal.damping_ratio, 0.01);
  EXPECT_NEAR(board.natural_frequency_hz, 0.8, 1e-6);
  EXPECT_NEAR(board.damping_ratio, 0.8, 1e-6);
  // The board still weighs right once the pan settles.
  EXPECT_NEAR(cell.ports().scale->settled_mass_mg(), cell.world().mass_in_source_mg(), 0.3);
}

TEST(CellMismatch, ScoopGeometryMakesTheWorldsScoopLargerNotTheCellFiles) {
  const gsv::CellConfig builtin = gsv::builtin_simulated_cell();
  SimulatedCell nominal(builtin, options({}));
  SimulatedCell cell(builtin, options({"scoop-geometry"}));
  const gsv::ScooperConfig& s = cell.config().scooper;
  EXPECT_EQ(s.floor_length_mm, builtin.scooper.floor_length_mm);
  EXPECT_EQ(s.floor_width_mm, builtin.scooper.floor_width_mm);
  EXPECT_EQ(s.wall_height_mm, builtin.scooper.wall_height_mm);
  EXPECT_EQ(s.capacity_mg, builtin.scooper.capacity_mg);
  const gw::ScoopGeometry& w = cell.world().config().scoop;
  EXPECT_DOUBLE_EQ(w.floor_length_mm, 1.05 * s.floor_length_mm);
  EXPECT_DOUBLE_EQ(w.floor_width_mm, 1.05 * s.floor_width_mm);
  EXPECT_DOUBLE_EQ(w.wall_height_mm, 1.05 * s.wall_height_mm);
  EXPECT_NEAR(
      cell.world().scoop_contents().capacity_mg() / nominal.world().scoop_contents().capacity_mg(),
      1.157625, 1e-9);
}

TEST(CellMismatch, CameraMismatchesChangeTheImageNotTheCameraThePerceptionIsGiven) {
  const gsv::CellConfig builtin = gsv::builtin_simulated_cell();
  SimulatedCell nominal(builtin, options({}));
  const cv::Mat reference = nominal.world().render_camera_bgr(nominal.clock().now());
  for (const std::string name :
       {"coverage-curve", "floor-colour", "uneven-light", "glare", "camera-gain", "camera-lens"}) {
    SimulatedCell cell(builtin, options({name}));
    const cv::Mat img = cell.world().render_camera_bgr(cell.clock().now());
    ASSERT_EQ(img.size(), reference.size());
    EXPECT_GT(cv::norm(img, reference, cv::NORM_L1) / static_cast<double>(img.total()), 0.5)
        << name;
    EXPECT_EQ(cell.config().camera.mm_per_px, builtin.camera.mm_per_px) << name;
    EXPECT_EQ(cell.config().camera.container_centre_px, builtin.camera.container_centre_px) << name;
  }
}

TEST(CellMismatch, ScaleDriftIsTheWorldsScale) {
  SimulatedCell cell(gsv::builtin_simulated_cell(), options({"scale-drift"}));
  EXPECT_EQ(cell.world().config().scale.drift_ramp_mg_per_min, 1.0);
  EXPECT_EQ(cell.world().config().scale.drift_sd_mg, 0.3);
  // The board is commissioned as on the nominal cell, and weighs right at the start.
  EXPECT_NEAR(cell.board_pan_calibration().natural_frequency_hz, 0.8, 1e-6);
  EXPECT_NEAR(cell.ports().scale->settled_mass_mg(), cell.world().mass_in_source_mg(), 0.5);
}

TEST(CellMismatch, AllAppliesEveryMismatchAndStatusSaysSo) {
  SimulatedCell cell(gsv::builtin_simulated_cell(), options({"all"}));
  std::vector<std::string> names;
  for (const gw::Mismatch& m : gw::mismatches()) names.emplace_back(m.name);
  EXPECT_EQ(cell.mismatches(), names);
  const std::string line = status_of(cell, "world mismatches");
  for (const std::string& n : names) EXPECT_NE(line.find(n), std::string::npos) << line;
  const gw::WorldConfig& w = cell.world().config();
  EXPECT_GT(w.camera.coverage_gamma_shape, 0.0);
  EXPECT_GT(w.camera.glare_peak_levels, 0.0);
  EXPECT_NEAR(w.scale.natural_frequency_hz, 0.72, 1e-12);
  EXPECT_GT(w.scoop.floor_width_mm, cell.config().scooper.floor_width_mm);
}

TEST(CellMismatch, AnUnknownNameIsRefusedNamingItAndTheValidNames) {
  for (const auto& open : {std::function<void(const gsv::SimulatedCellOptions&)>(
                               [](const gsv::SimulatedCellOptions& o) {
                                 SimulatedCell(gsv::builtin_simulated_cell(), o);
                               }),
                           std::function<void(const gsv::SimulatedCellOptions&)>(
                               [](const gsv::SimulatedCellOptions& o) {
                                 (void)granular::cell::cell_backends().open_simulated(
                                     gsv::builtin_simulated_cell(), o);
                               })}) {
    try {
      open(options({"glare", "no-such-mismatch"}));
      FAIL() << "no error";
    } catch (const granular::UsageError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("'no-such-mismatch'"), std::string::npos) << what;
      for (const gw::Mismatch& m : gw::mismatches())
        EXPECT_NE(what.find(m.name), std::string::npos) << what;
    }
  }
}
