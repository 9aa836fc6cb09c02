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
