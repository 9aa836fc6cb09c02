#include <gtest/gtest.h>

#include "common/scratch.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/common/errors.hpp"

namespace gsv = granular::supervisor;

TEST(SimulatedCell, TheScaleThroughTheFirmwareReadsTheWorldsSourceMass) {
  gsv::SimulatedCellOptions o;
  o.container_mg = 1834.0;
  o.seed = 5;
  granular::cell::SimulatedCell cell(gsv::builtin_simulated_cell(), o);
  const double mg = cell.ports().scale->settled_mass_mg();
  EXPECT_NEAR(mg, cell.world().mass_in_source_mg(), 0.2);
  EXPECT_NEAR(mg, 1834.0, 0.2);
}

TEST(SimulatedCell, RefusesAnUnknownMaterial) {
  gsv::SimulatedCellOptions o;
  o.material = "unobtainium";
  EXPECT_THROW(granular::cell::SimulatedCell(gsv::builtin_simulated_cell(), o),
               granular::UsageError);
}

#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "granular/supervisor/supervisor.hpp"

namespace {
std::filesystem::path temp_store(const std::string& name) {
  return granular::testing::scratch_file(name);
}
}  // namespace

TEST(SimulatedCell, BaselineDispenseEndToEnd) {
  gsv::SimulatedCellOptions o;
  o.container_mg = 2000.0;
  o.seed = 3;
  granular::cell::SimulatedCell cell(gsv::builtin_simulated_cell(), o);
  granular::store::TrialStore store(temp_store("baseline.sqlite"));
  const auto wall = std::chrono::steady_clock::now();
  gsv::DispenseResult r;
  try {
    // As the CLI and the bench run it: the referee measures the true result around it.
    r = gsv::dispense_refereed(cell, cell.ports(), cell.config(), store,
                               {50.0, gsv::Strategy::baseline}, {},
                               [](const std::string& l) { std::printf("  %s\n", l.c_str()); });
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  std::printf("%s\nwall %.2f s for %.1f s simulated\n", gsv::to_json(r).c_str(), wall_s,
              cell.clock().now_s());
  ASSERT_TRUE(r.true_dispensed_mg.has_value());
  EXPECT_NEAR(*r.true_dispensed_mg, 50.0, 1.0);
  EXPECT_TRUE(r.within_tolerance) << r.message;
}

// The controller as the shipped RAPID module runs it with a short \CondTime (every still wait
// of the host ends a session and the loop starts the next) behind a slow network (80 ms end
// to end plus jitter): a whole dispense rides through, within tolerance.
TEST(SimulatedCell, ADispenseRidesThroughSessionEndsAndAnEightyMillisecondLink) {
  gsv::SimulatedCellOptions o;
  o.container_mg = 2500.0;
  o.seed = 4;
  gsv::CellConfig config = gsv::builtin_simulated_cell();
  config.robot.max_reference_deviation_deg = 30;  // the delay's share of the tracking error
  granular::cell::LinkFaults link;
  link.adjust_controller = [](granular::robot_sim::SimulatedControllerConfig& c) {
    c.cond_time = std::chrono::milliseconds(500);
    c.transport_delay = std::chrono::milliseconds(80);
    c.transport_jitter = std::chrono::milliseconds(8);
  };
  granular::cell::SimulatedCell cell(config, o, link);
  granular::store::TrialStore store(temp_store("sessions.sqlite"));
  gsv::DispenseResult r;
  try {
    r = gsv::dispense_refereed(cell, cell.ports(), cell.config(), store,
                               {40.0, gsv::Strategy::baseline}, {}, {});
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  std::printf("%s\nsessions: %llu started, %llu ended converged, %llu resumed in a motion\n",
              gsv::to_json(r).c_str(),
              static_cast<unsigned long long>(cell.robot_sessions_started()),
              static_cast<unsigned long long>(cell.robot_sessions_converged()),
              static_cast<unsigned long long>(cell.egm_stats().sessions_resumed));
  ASSERT_TRUE(r.true_dispensed_mg.has_value());
  EXPECT_NEAR(*r.true_dispensed_mg, 40.0, 1.0);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_GT(cell.robot_sessions_converged(), 5U) << "the host's waits ended sessions";
  EXPECT_EQ(cell.robot_comm_timeouts(), 0U);
}

// The cell file's scooper is the tool the arm carries: its TCP offset and scoop dimensions
// drive the planned motion and the world alike. A longer tool puts the arm elsewhere for the
// same scoop pose, and the scoop still takes material (motion and world agree on where
// the scoop is); the world's scoop has the file's dimensions.
TEST(SimulatedCell, TheCellFilesScooperDrivesMotionAndWorld) {
  gsv::SimulatedCellOptions o;
  o.container_mg = 3000.0;
  o.seed = 2;
  auto scoop_with = [&](double tcp_offset_mm, double floor_length_mm) {
    gsv::CellConfig config = gsv::builtin_simulated_cell();
    config.scooper.tcp_offset_mm = tcp_offset_mm;
    config.scooper.floor_length_mm = floor_length_mm;
    auto cell = std::make_unique<granular::cell::SimulatedCell>(config, o);
    const auto home = cell->robot_joints_deg();
    EXPECT_DOUBLE_EQ(cell->world().config().scoop.floor_length_mm, floor_length_mm);
    cell->ports().robot->scoop({{8.0, 0.0}, {16.0, 0.0}}, gsv::ScoopDive::capture);
    return std::make_pair(home, cell->world().mass_in_scoop_mg());
  };
  const auto [home_140, taken_140] = scoop_with(140.0, 30.0);
  const auto [home_170, taken_170] = scoop_with(170.0, 30.0);
  const auto [home_long, taken_long] = scoop_with(140.0, 36.0);
  std::printf("scoop took %.0f mg (tcp 140 mm), %.0f mg (tcp 170 mm), %.0f mg (36 mm floor)\n",
              taken_140, taken_170, taken_long);
  double moved = 0;
  for (std::size_t j = 0; j < 6; ++j) moved = std::max(moved, std::abs(home_170[j] - home_140[j]));
  EXPECT_GT(moved, 3.0) << "a 30 mm longer tool: other joints for the same home pose";
  // A world that took the default tool while the arm carried the 170 mm one would see the
  // scoop 30 mm above where it is, over a bed a few mm deep: nothing taken.
  EXPECT_GT(taken_140, 10.0);
  EXPECT_GT(taken_170, 10.0) << "the world sees the scoop where the motion put it";
  EXPECT_GT(taken_long, 10.0);
}
