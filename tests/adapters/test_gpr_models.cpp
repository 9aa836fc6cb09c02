// The GPR adapters fitted from a store: ready only with enough trials; predictions and
// inverses follow the data.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "common/fake_cell.hpp"
#include "common/scratch.hpp"
#include "granular/adapters/gpr_models.hpp"
#include "granular/adapters/seen_scoop_model.hpp"
#include "granular/supervisor/cell_config.hpp"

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

namespace {

// A material of the transfer test: how much a scoop takes (density) and where the pour
// begins and how fast it grows with the angle.
struct Material {
  std::string name;
  double density, onset_deg, span_deg;
  [[nodiscard]] double scooped_mg(double score, double container_mg) const {
    return density * 180.0 * std::tanh(score / 3.0) * std::sqrt(container_mg / 2000.0);
  }
  [[nodiscard]] double poured_mg(const gsv::PourParams& p, double inscoop_mg) const {
    const double x = (p.angle_deg - onset_deg + 8.0 * (p.accel_factor - 0.6)) / span_deg;
    return inscoop_mg * 0.9 / (1.0 + std::exp(-4.0 * x));
  }
};

void add_training(gs::TrialStore& store, const Material& m, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> score(0.5, 6.0), mass(1000, 3000), angle(30, 80),
      accel(0.2, 1.0), inscoop(150, 450);
  std::normal_distribution<double> noise(0.0, 1.0);
  const gs::TrialHeader header{.cell = "c", .material = m.name, .training = true};
  for (int i = 0; i < n; ++i) {
    const double sc = score(rng), ms = mass(rng);
    store.add_trial(gs::TrialRecord{
        header, gs::ScoopTrial{.score = sc,
                               .container_mg = ms,
                               .scooped_mg = m.scooped_mg(sc, ms) + 3.0 * m.density * noise(rng)}});
    const gsv::PourParams pp{angle(rng), accel(rng)};
    const double in = inscoop(rng);
    store.add_trial(gs::TrialRecord{
        header, gs::PourTrial{.angle_deg = pp.angle_deg,
                              .accel_factor = pp.accel_factor,
                              .inscoop_mg = in,
                              .poured_mg = std::max(0.0, m.poured_mg(pp, in) + 2.0 * noise(rng))}});
  }
}

// Held-out RMSE of both models against the material's noise-free truth.
std::pair<double, double> held_out_rmse(granular::adapters::GprModelSet& models,
                                        const Material& m) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> score(0.5, 6.0), mass(1000, 3000), angle(30, 80),
      accel(0.2, 1.0), inscoop(150, 450);
  double scoop = 0.0, pour = 0.0;
  constexpr int kPoints = 300;
  for (int i = 0; i < kPoints; ++i) {
    const double sc = score(rng), ms = mass(rng);
    scoop += std::pow(models.scoop().predict(sc, ms).mean_mg - m.scooped_mg(sc, ms), 2);
    const gsv::PourParams pp{angle(rng), accel(rng)};
    const double in = inscoop(rng);
    pour += std::pow(models.pour().predict(pp, in).mean_mg - m.poured_mg(pp, in), 2);
  }
  return {std::sqrt(scoop / kPoints), std::sqrt(pour / kPoints)};
}

}  // namespace

TEST(GprModels, TransferFromOtherMaterialsBeatsThePlainFitOnTwentyTrials) {
  const Material a{"new", 1.0, 52.0, 14.0}, b{"sand", 1.6, 46.0, 11.0},
      c{"flakes", 0.5, 58.0, 18.0};
  double plain_scoop = 0.0, plain_pour = 0.0, moved_scoop = 0.0, moved_pour = 0.0;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const fs::path p =
        granular::testing::scratch_file("transfer" + std::to_string(seed) + ".sqlite");
    gs::TrialStore store(p);
    add_training(store, b, 100, 10 + seed);
    add_training(store, c, 100, 20 + seed);
    add_training(store, a, 20, 30 + seed);
    granular::adapters::GprModelSet plain;
    plain.refit(store, "c", "new");
    granular::adapters::GprModelSettings settings;
    settings.transfer = true;
    granular::adapters::GprModelSet moved(settings);
    moved.refit(store, "c", "new");
    ASSERT_TRUE(plain.scoop().ready() && plain.pour().ready());
    ASSERT_TRUE(moved.scoop().ready() && moved.pour().ready());
    // The transferred models name their sources; the plain ones have none.
    ASSERT_TRUE(moved.gpr_pour().model()->transfer());
    EXPECT_EQ(moved.gpr_pour().model()->transfer()->describe(),
              "flakes (100 trials), sand (100 trials)");
    EXPECT_EQ(granular::adapters::transfer_summary(moved.gpr_scoop().model(), true),
              "transferred from flakes (100 trials), sand (100 trials)");
    EXPECT_FALSE(plain.gpr_pour().model()->transfer());
    EXPECT_EQ(granular::adapters::transfer_summary(plain.gpr_pour().model(), false), "");
    const auto [ps, pp] = held_out_rmse(plain, a);
    const auto [ms, mp] = held_out_rmse(moved, a);
    std::printf(
        "seed %u: scoop RMSE plain %.2f transferred %.2f mg; pour plain %.2f "
        "transferred %.2f mg\n",
        seed, ps, ms, pp, mp);
    plain_scoop += ps;
    plain_pour += pp;
    moved_scoop += ms;
    moved_pour += mp;
  }
  EXPECT_LT(moved_scoop, plain_scoop);
  EXPECT_LT(moved_pour, plain_pour);
}

TEST(GprModels, TransferWithoutOtherMaterialsIsThePlainFit) {
  const fs::path p = granular::testing::scratch_file("transfer-alone.sqlite");
  gs::TrialStore store(p);
  add_training(store, Material{"new", 1.0, 52.0, 14.0}, 20, 5);
  add_training(store, Material{"few", 1.0, 50.0, 14.0}, 5, 6);  // too few to transfer from
  granular::adapters::GprModelSettings settings;
  settings.transfer = true;
  granular::adapters::GprModelSet moved(settings), plain;
  moved.refit(store, "c", "new");
  plain.refit(store, "c", "new");
  ASSERT_TRUE(moved.pour().ready());
  EXPECT_FALSE(moved.gpr_pour().model()->transfer());
  EXPECT_EQ(granular::adapters::transfer_summary(moved.gpr_pour().model(), true),
            "not transferred (no other material on this cell with enough trials)");
  EXPECT_DOUBLE_EQ(moved.pour().predict({55, 0.6}, 300).mean_mg,
                   plain.pour().predict({55, 0.6}, 300).mean_mg);
}

// `granular train --transfer` records its choice in the store; the models every later command
// builds (make_gpr_models, and the seen scoop model's set, whose pour model is GPR) fit with
// the transfer from then on, and the plain fit again once a plain train records that.
TEST(GprModels, TheStoresRecordedChoiceMakesLaterModelsTransferred) {
  const fs::path p = granular::testing::scratch_file("transfer-recorded.sqlite");
  gs::TrialStore store(p);
  add_training(store, Material{"sand", 1.6, 46.0, 11.0}, 60, 41);
  add_training(store, Material{"new", 1.0, 52.0, 14.0}, 20, 42);
  gsv::CellConfig cell = gsv::builtin_simulated_cell();
  cell.name = "c";
  cell.material.name = "new";
  granular::adapters::GprModelSettings on;
  on.transfer = true;
  granular::adapters::GprModelSet moved(on), plain;
  moved.refit(store, "c", "new");
  plain.refit(store, "c", "new");
  const double moved_mg = moved.pour().predict({55, 0.6}, 300).mean_mg;
  const double plain_mg = plain.pour().predict({55, 0.6}, 300).mean_mg;
  ASSERT_NE(moved_mg, plain_mg) << "the prior must change the fit for this test to tell";
  const auto seen = granular::adapters::make_models_for(granular::adapters::ScoopModelKind::seen);

  EXPECT_FALSE(granular::adapters::recorded_settings(store, cell).transfer);
  EXPECT_DOUBLE_EQ(
      granular::adapters::make_gpr_models(store, cell)->pour().predict({55, 0.6}, 300).mean_mg,
      plain_mg);
  gs::ModelChoice transfer;
  transfer.transfer = true;
  transfer.transferred_from = "sand (60 trials)";
  store.record_model_choice("c", "new", transfer);
  EXPECT_TRUE(granular::adapters::recorded_settings(store, cell).transfer);
  EXPECT_DOUBLE_EQ(
      granular::adapters::make_gpr_models(store, cell)->pour().predict({55, 0.6}, 300).mean_mg,
      moved_mg);
  EXPECT_DOUBLE_EQ(seen(store, cell)->pour().predict({55, 0.6}, 300).mean_mg, moved_mg);
  store.record_model_choice("c", "new", gs::ModelChoice{});
  EXPECT_DOUBLE_EQ(
      granular::adapters::make_gpr_models(store, cell)->pour().predict({55, 0.6}, 300).mean_mg,
      plain_mg);
}

namespace {
// Scoops with seen inputs: what a scoop takes is a share of the band's mass, the share
// growing with the height under the lip (a material's density scales both).
void add_seen_training(gs::TrialStore& store, const std::string& material, double density, int n,
                       unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> score(0.5, 6.0), mass(1000, 3000), band(20, 400),
      lip(0.1, 2.0), path(5, 30);
  std::normal_distribution<double> noise(0.0, 1.0);
  const gs::TrialHeader header{.cell = "c", .material = material, .training = true};
  for (int i = 0; i < n; ++i) {
    const double swept = density * band(rng), height = lip(rng);
    store.add_trial(gs::TrialRecord{
        header,
        gs::ScoopTrial{.score = score(rng),
                       .container_mg = density * mass(rng),
                       .swept_mg = swept,
                       .lip_height_mm = height,
                       .path_in_material_mm = path(rng),
                       .scooped_mg = swept * (0.2 + 0.3 * height) + 2.0 * density * noise(rng)}});
  }
}
}  // namespace

// The seen scoop model takes the prior from the other materials' seen scoops as the paper's
// model does, and its set says what each model was transferred from (what `granular train
// --transfer` prints and records).
TEST(GprModels, TheSeenScoopModelTakesThePriorToo) {
  const fs::path p = granular::testing::scratch_file("transfer-seen.sqlite");
  gs::TrialStore store(p);
  add_seen_training(store, "sand", 1.6, 80, 51);
  add_seen_training(store, "flakes", 0.5, 80, 52);
  add_seen_training(store, "new", 1.0, 12, 53);
  add_training(store, Material{"sand", 1.6, 46.0, 11.0}, 30, 54);  // pours for the pour model
  add_training(store, Material{"new", 1.0, 52.0, 14.0}, 12, 55);
  granular::adapters::GprModelSettings on;
  on.transfer = true;
  granular::adapters::SeenGprModelSet moved(on), plain;
  moved.refit(store, "c", "new");
  plain.refit(store, "c", "new");
  const gsv::ScoopView view{3.0, 2000.0, gsv::SeenInputs{200.0, 1.0, 20.0}};
  const double moved_mg = moved.scoop().predict_inputs(view).mean_mg;
  const double plain_mg = plain.scoop().predict_inputs(view).mean_mg;
  EXPECT_NE(moved_mg, plain_mg);
  const gsv::TransferInfo info = moved.transfer_info();
  EXPECT_EQ(info.scoop, "transferred from flakes (80 trials), sand (80 trials)");
  EXPECT_EQ(info.pour, "transferred from sand (30 trials)");
  EXPECT_EQ(info.sources, "flakes (80 trials), sand (80 trials)");
  const gsv::TransferInfo none = plain.transfer_info();
  EXPECT_EQ(none.scoop, "");
  EXPECT_EQ(none.pour, "");
  EXPECT_EQ(none.sources, "");
}
