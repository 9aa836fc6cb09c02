// The GPR adapters fitted from a store: ready only with enough trials; predictions and
// inverses follow the data.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "common/fake_cell.hpp"
#include "common/scratch.hpp"
#include "granular/adapters/gpr_models.hpp"

namespace gsv = granular::supervisor;
namespace gs = granular::store;
namespace fs = std::filesystem;

TEST(GprModels, FitFromTheStoreAndInvert) {
  const fs::path p = granular::testing::scratch_file("gprm.sqlite");
  gs::TrialStore store(p);
  granular::adapters::GprModelSet models;
  models.refit(store, "c", "m");
  EXPECT_FALSE(models.scoop().ready());
  EXPECT_FALSE(models.pour().ready());

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> score(0.5, 6.0), mass(1000, 3000), angle(30, 80),
      accel(0.2, 1.0), inscoop(100, 400);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int i = 0; i < 40; ++i) {
    const gs::TrialHeader header{.cell = "c", .material = "m"};
    const double sc = score(rng), ms = mass(rng);
    store.add_trial(gs::TrialRecord{
        header,
        gs::ScoopTrial{.score = sc,
                       .container_mg = ms,
                       .scooped_mg = fake::scoop_mean_mg(sc, ms) * (1 + 0.1 * noise(rng))}});
    const gsv::PourParams pp{angle(rng), accel(rng)};
    const double in = inscoop(rng);
    store.add_trial(gs::TrialRecord{
        header,
        gs::PourTrial{.angle_deg = pp.angle_deg,
                      .accel_factor = pp.accel_factor,
                      .inscoop_mg = in,
                      .poured_mg = std::max(0.0, in * fake::pour_fraction(pp) + noise(rng))}});
  }
  models.refit(store, "c", "m");
  ASSERT_TRUE(models.scoop().ready());
  ASSERT_TRUE(models.pour().ready());
  const auto at = models.scoop().predict(4.0, 2000.0);
  EXPECT_NEAR(at.mean_mg, fake::scoop_mean_mg(4.0, 2000.0), 15.0);
  const double score_needed = models.scoop().score_for(100.0, 2000.0);
  EXPECT_NEAR(models.scoop().predict(score_needed, 2000.0).mean_mg, 100.0, 1.0);
  const gsv::PourParams params = models.pour().params_for(60.0, 250.0);
  EXPECT_GE(params.angle_deg, 30.0);
  EXPECT_LE(params.angle_deg, 80.0);
  EXPECT_NEAR(models.pour().predict(params, 250.0).mean_mg, 60.0, 1.0);
  // Online update: a new trial moves the prediction toward it.
  const double before = models.pour().predict({55, 0.6}, 300).mean_mg;
  for (int i = 0; i < 5; ++i) models.pour().add({55, 0.6}, 300, before + 20);
  EXPECT_GT(models.pour().predict({55, 0.6}, 300).mean_mg, before + 5);
}
