// The trained store of the rig tests (CTest fixture `rig_models`): `granular train` on the
// rig cell's simulated twin, the built-in simulated cell under the rig's cell name (the
// rig's world, geometry and material are the built-in cell's, and models are kept per cell
// name and material). The rig dispenses that test a transport, a stop or a scale, not
// training, take a copy (test::trained_rig_store) and dispense with gpr in well under a
// minute of real time, where the untrained baseline takes two. Made once per build tree:
// a second run (the CI's second CTest pass) finds the store and checks it.
#include <gtest/gtest.h>

#include <fstream>

#include "granular/adapters/gpr_models.hpp"
#include "granular/rig/cell_file.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

supervisor::CellConfig twin_cell() {
  supervisor::CellConfig c = supervisor::builtin_simulated_cell();
  c.name = kRigCellName;
  return c;
}

/// True when the store at `path` has ready scoop and pour models for the rig's cell.
bool models_ready(const fs::path& path) {
  store::TrialStore store(path);
  auto models = adapters::make_gpr_models(store, twin_cell());
  return models->scoop().ready() && models->pour().ready();
}

TEST(RigModels, TrainedOnTheRigCellsSimulatedTwin) {
  const fs::path final_path = test::rig_models_store_path();
  if (fs::exists(final_path)) {
    EXPECT_TRUE(models_ready(final_path)) << final_path << " holds no ready models";
    return;
  }
  const fs::path dir = final_path.parent_path() / "rig-models-work";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path twin = dir / "twin.yaml";
  std::ofstream(twin) << supervisor::to_yaml(twin_cell());
  const fs::path tmp = dir / "store.sqlite";
  // 30 cycles: enough that a gpr dispense of 30-50 mg from the rig's 3500 mg takes one
  // scoop and a few shakes (10 cycles leave it slower than the baseline).
  const test::RunResult r =
      test::granular({"train", "--cell", twin.string(), "--trials", "30", "--container", "3500",
                      "--seed", "11", "--store", tmp.string(), "--progress", "none"},
                     dir / "train.log", 600000ms);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(models_ready(tmp)) << r.output;
  fs::rename(tmp, final_path);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace granular::rig
