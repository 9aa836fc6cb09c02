// The whole loop on the in-process cell: a grid of targets x source masses (edge cases
// 1000-3000 mg and a regular case above 3000 mg) x seeds, gpr with the models of a shared
// training store (tests/cell/CMakeLists.txt), every result within +/-1 mg by the world's
// truth.
//
// Tighter and smaller (TightGrid): +/-0.5 mg requests, 5 mg and 10 mg among them, land within
// +/-0.5 mg by the world's truth, with the same store.
//
// The two thin-source cases (200 mg and 120 mg from 1000 mg, a layer about 0.2 mm thick)
// are in: the blade cuts to a grain above the floor, strokes gather toward one pile point
// fixed by the first view and end short of it, and the scoop ends there.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>

#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/supervisor/trainer.hpp"

namespace gsv = granular::supervisor;
namespace fs = std::filesystem;

namespace {

struct GridCase {
  double target_mg, source_mg;
  std::uint64_t seed;
};

/// The shared store and models of both grids (SetUpTestSuite of each).
template <typename Case>
class StoreFixture : public testing::TestWithParam<Case> {
 protected:
  static void SetUpTestSuite() {
    path_ = fs::temp_directory_path() / ("granular-grid-" + std::to_string(::getpid()) + ".sqlite");
    fs::remove(path_);
    // The fixture's store (trained once by `granular train` for all cases), copied: each
    // case's dispense adds its own trials.
    const char* shared = std::getenv("GRANULAR_GRID_STORE");
    if (shared != nullptr && fs::exists(shared)) fs::copy_file(shared, path_);
    store_ = new granular::store::TrialStore(path_);
    if (shared == nullptr || !fs::exists(shared)) {
      std::mt19937_64 rng(5);
      std::uniform_real_distribution<double> mass(1000.0, 3500.0);
      for (int i = 0; i < 12; ++i) {
        gsv::SimulatedCellOptions o;
        o.container_mg = mass(rng);
        o.seed = 500 + static_cast<std::uint64_t>(i);
        granular::cell::SimulatedCell c(gsv::builtin_simulated_cell(), o);
        gsv::Trainer(c.clock(), c.config(), c.ports(), *store_).run_cycle(rng);
      }
    }
    models_ = granular::adapters::make_gpr_models(*store_, gsv::builtin_simulated_cell()).release();
  }
  void SetUp() override {
    ASSERT_TRUE(models_->scoop().ready());
    ASSERT_TRUE(models_->pour().ready());
  }
  /// A fresh in-process cell holding `source_mg` in its source (the world's seed `seed`).
  static std::unique_ptr<granular::cell::SimulatedCell> make_cell(double source_mg,
                                                                  std::uint64_t seed) {
    gsv::SimulatedCellOptions o;
    o.container_mg = source_mg;
    o.seed = seed;
    return std::make_unique<granular::cell::SimulatedCell>(gsv::builtin_simulated_cell(), o);
  }
  /// The cell's ports with the shared store's models.
  static gsv::CellPorts ports_with_models(granular::cell::SimulatedCell& cell) {
    gsv::CellPorts ports = cell.ports();
    ports.scoop_model = &models_->scoop();
    ports.pour_model = &models_->pour();
    return ports;
  }
  static void TearDownTestSuite() {
    delete models_;
    delete store_;
    fs::remove(path_);
  }
  static inline fs::path path_;
  static inline granular::store::TrialStore* store_ = nullptr;
  static inline gsv::ModelSet* models_ = nullptr;
};

using DispenseGrid = StoreFixture<GridCase>;

struct TightCase {
  double target_mg, source_mg;
  std::uint64_t seed;
  double tolerance_mg;
};
using TightGrid = StoreFixture<TightCase>;

}  // namespace

TEST_P(TightGrid, GprResultIsWithinTheRequestsToleranceByTheWorldsTruth) {
  const TightCase g = GetParam();
  const auto made = make_cell(g.source_mg, g.seed);
  granular::cell::SimulatedCell& cell = *made;
  ASSERT_DOUBLE_EQ(cell.config().tolerance_mg, 1.0);  // the request's tolerance, not the cell's
  const gsv::CellPorts ports = ports_with_models(cell);
  const gsv::DispenseResult r = gsv::dispense_refereed(
      cell, ports, cell.config(), *store_, {g.target_mg, gsv::Strategy::gpr, g.tolerance_mg});
  ASSERT_TRUE(r.true_dispensed_mg.has_value());
  EXPECT_DOUBLE_EQ(r.tolerance_mg, g.tolerance_mg);
  EXPECT_NEAR(*r.true_dispensed_mg, g.target_mg, g.tolerance_mg) << gsv::to_json(r);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  // The store's record carries the request's tolerance.
  const auto dispenses = store_->dispenses();
  ASSERT_FALSE(dispenses.empty());
  EXPECT_EQ(dispenses.back().id, r.dispense_id);
  EXPECT_DOUBLE_EQ(dispenses.back().tolerance_mg, g.tolerance_mg);
}

INSTANTIATE_TEST_SUITE_P(SmallTargetsAndHalfAMilligram, TightGrid,
                         testing::Values(TightCase{5, 2000, 1, 0.5}, TightCase{10, 1500, 2, 0.5},
                                         TightCase{5, 3200, 3, 0.5}, TightCase{60, 2000, 1, 0.5},
                                         TightCase{150, 3000, 2, 0.5}));

TEST_P(DispenseGrid, GprResultIsWithinOneMilligramByTheWorldsTruth) {
  const GridCase g = GetParam();
  const auto made = make_cell(g.source_mg, g.seed);
  granular::cell::SimulatedCell& cell = *made;
  const gsv::CellPorts ports = ports_with_models(cell);
  // As the CLI and the bench run it: the referee measures the true result around it.
  const gsv::DispenseResult r = gsv::dispense_refereed(cell, ports, cell.config(), *store_,
                                                       {g.target_mg, gsv::Strategy::gpr});
  ASSERT_TRUE(r.true_dispensed_mg.has_value());
  EXPECT_NEAR(*r.true_dispensed_mg, g.target_mg, 1.0) << gsv::to_json(r);
  EXPECT_NEAR(cell.world().mass_in_target_mg(), *r.true_dispensed_mg, 1e-9);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  // Under the cell's edge-case limit a source is an edge case whatever the models say. A
  // fuller one can be an edge case too (when the scoop model predicts that a scoop of the
  // view takes too little, as for seed 3's layouts here), so that side asserts nothing.
  if (g.source_mg < cell.config().limits.edge_case_below_mg) {
    EXPECT_EQ(r.dispense_case, gsv::DispenseCase::edge);
  }
}

INSTANTIATE_TEST_SUITE_P(TargetsSourcesSeeds, DispenseGrid,
                         testing::Values(GridCase{20, 1000, 1}, GridCase{120, 1000, 2},
                                         GridCase{120, 1000, 3}, GridCase{200, 1000, 2},
                                         GridCase{50, 2000, 1}, GridCase{200, 2000, 2},
                                         GridCase{30, 3000, 3}, GridCase{150, 3000, 1},
                                         GridCase{80, 4500, 2}, GridCase{200, 4500, 3}));
