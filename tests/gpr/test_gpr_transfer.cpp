// Transfer from other materials (transfer.hpp): a model of a new material fitted to 20
// trials with a prior learned from two other materials' 100 trials each predicts the new
// material better (held-out RMSE against the noise-free truth) than a plain fit to the same
// 20 trials; the prior's change of units; the prior kept by refits and model files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "granular/common/errors.hpp"
#include "granular/gpr/gp_model.hpp"
#include "granular/gpr/model_file.hpp"
#include "granular/gpr/transfer.hpp"

namespace granular::gpr {
namespace {

// A synthetic material's pour: the poured fraction of the scoop's contents rises as a
// sigmoid of the angle past the material's onset (earlier with more acceleration); what
// differs between materials is the onset, the steepness and how much flows at most.
struct PourMaterial {
  double onset_deg, steepness_per_deg, max_fraction, noise_mg;
  double truth(const std::vector<double>& x) const {
    const double angle = x[0], accel = x[1], inscoop = x[2];
    const double onset = onset_deg - 6.0 * (accel - 0.6);
    return max_fraction * inscoop / (1.0 + std::exp(-steepness_per_deg * (angle - onset)));
  }
};

// A synthetic material's scoop: the scooped mass saturates with the path's score and grows
// with the container's mass; the density scales it.
struct ScoopMaterial {
  double density, half_score, noise_mg;
  double truth(const std::vector<double>& x) const {
    const double score = x[0], container = x[1];
    return density * 400.0 * (1.0 - std::exp(-score / half_score)) *
           (1.0 - std::exp(-container / 1500.0));
  }
};

template <class Material>
std::vector<Trial> trials_of(const Material& m, const char* kind, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> a(30.0, 80.0), c(0.2, 1.0), s(300.0, 700.0);
  std::uniform_real_distribution<double> score(0.5, 6.0), container(500.0, 3500.0);
  std::normal_distribution<double> noise(0.0, m.noise_mg);
  std::vector<Trial> out;
  for (int i = 0; i < n; ++i) {
    const std::vector<double> x = std::string(kind) == "pour"
                                      ? std::vector<double>{a(rng), c(rng), s(rng)}
                                      : std::vector<double>{score(rng), container(rng)};
    out.push_back({x, m.truth(x) + noise(rng)});
  }
  return out;
}

template <class Material>
double rmse(const GpModel& model, const Material& m, const char* kind) {
  const auto test = trials_of(m, kind, 400, 999);
  double sum = 0.0;
  for (const auto& t : test) {
    const double e = model.predict(t.inputs).mean_mg - m.truth(t.inputs);
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(test.size()));
}

template <class Material>
void expect_transfer_beats_plain(const char* kind, const Material& a, const Material& b,
                                 const Material& c) {
  FitOptions options;
  options.starts = 3;
  const ModelSpec spec = spec_for_kind(kind);
  const GpModel mb = GpModel::fit(spec, trials_of(b, kind, 100, 11), ModelChoices{}, options);
  const GpModel mc = GpModel::fit(spec, trials_of(c, kind, 100, 12), ModelChoices{}, options);
  ModelChoices transfer;
  transfer.transfer = learn_transfer_prior({&mb, &mc}, {{"B", 100}, {"C", 100}});
  // Five draws of the new material's 20 trials: transfer is better on average by a clear
  // margin, wins most draws, and avoids the plain fit's worst misfits.
  double plain_sum = 0.0, transfer_sum = 0.0, plain_worst = 0.0, transfer_worst = 0.0;
  int wins = 0;
  constexpr int kSeeds = 5;
  for (unsigned seed = 1; seed <= kSeeds; ++seed) {
    const auto few = trials_of(a, kind, 20, 100 + seed);
    const GpModel plain = GpModel::fit(spec, few, ModelChoices{}, options);
    const GpModel moved = GpModel::fit(spec, few, transfer, options);
    ASSERT_TRUE(moved.transfer().has_value());
    EXPECT_FALSE(plain.transfer().has_value());
    const double rp = rmse(plain, a, kind), rt = rmse(moved, a, kind);
    std::printf("%s seed %u: held-out RMSE plain %.3f mg, transferred %.3f mg\n", kind, seed, rp,
                rt);
    plain_sum += rp;
    transfer_sum += rt;
    wins += rt < rp ? 1 : 0;
    plain_worst = std::max(plain_worst, rp);
    transfer_worst = std::max(transfer_worst, rt);
  }
  EXPECT_LT(transfer_sum, 0.85 * plain_sum);
  EXPECT_GE(wins, 3);
  EXPECT_LT(transfer_worst, plain_worst);
}

TEST(Transfer, PourModelFromTwentyTrialsBeatsThePlainFit) {
  expect_transfer_beats_plain("pour", PourMaterial{52.0, 0.20, 0.85, 2.0},
                              PourMaterial{47.0, 0.25, 0.95, 2.0},
                              PourMaterial{58.0, 0.16, 0.75, 2.0});
}

TEST(Transfer, ScoopModelFromTwentyTrialsBeatsThePlainFit) {
  expect_transfer_beats_plain("scoop", ScoopMaterial{1.0, 1.6, 4.0}, ScoopMaterial{1.5, 1.3, 6.0},
                              ScoopMaterial{0.6, 2.0, 2.5});
}

TEST(Transfer, PriorOfOneSourceInItsOwnScalingIsItsOwnParameters) {
  // The portable form undoes each fit's scaling: mapped back into the source's own scaled
  // units, the centre is the source's packed parameters, and into another scaling the
  // controls' physical length scales, slope and midpoint are the same.
  const PourMaterial b{47.0, 0.25, 0.95, 2.0};
  const GpModel mb = GpModel::fit(spec_for_kind("pour"), trials_of(b, "pour", 60, 3),
                                  ModelChoices{}, FitOptions{});
  const TransferPrior p = learn_transfer_prior({&mb}, {{"B", 60}});
  ModelStructure homo = mb.structure();
  homo.noise = NoiseKind::kHomoscedastic;
  Hyperparameters h = mb.hyperparameters();
  h.noise_slopes.resize(0);
  const Eigen::VectorXd own = pack(homo, h);
  const ParameterPrior back = p.packed_for(mb.scaling());
  ASSERT_EQ(back.mean.size(), own.size());
  for (Eigen::Index i = 0; i < own.size(); ++i) EXPECT_NEAR(back.mean[i], own[i], 1e-12) << i;
  Scaling other = mb.scaling();
  other.x_scale *= 2.0;
  other.x_offset.array() += 5.0;
  const Hyperparameters moved = p.initial_for(other);
  // The controls (angle, accel) keep their physical length scales; the scoop's contents
  // (a mass, whose range scales with the density) keeps its length in its own scale.
  for (Eigen::Index j = 0; j < 2; ++j) {
    EXPECT_NEAR(moved.length_scales[j] * other.x_scale[j],
                h.length_scales[j] * mb.scaling().x_scale[j], 1e-9);
  }
  EXPECT_NEAR(moved.length_scales[2], h.length_scales[2], 1e-12);
  // Sigmoid on the angle (input 0): B x_scale and x0's physical position kept.
  EXPECT_NEAR(moved.mean_parameters[1] / other.x_scale[0],
              h.mean_parameters[1] / mb.scaling().x_scale[0], 1e-12);
  EXPECT_NEAR(other.x_offset[0] + moved.mean_parameters[2] * other.x_scale[0],
              mb.scaling().x_offset[0] + h.mean_parameters[2] * mb.scaling().x_scale[0], 1e-9);
  EXPECT_TRUE((back.sd.array() > 0.0).all());
}

TEST(Transfer, RefitsAndModelFilesKeepThePrior) {
  const PourMaterial a{52.0, 0.20, 0.85, 2.0}, b{47.0, 0.25, 0.95, 2.0};
  const ModelSpec spec = spec_for_kind("pour");
  const GpModel mb = GpModel::fit(spec, trials_of(b, "pour", 60, 3), ModelChoices{}, FitOptions{});
  ModelChoices choices;
  choices.transfer = learn_transfer_prior({&mb}, {{"glass_beads", 60}});
  GpModel m = GpModel::fit(spec, trials_of(a, "pour", 20, 4), choices, FitOptions{});
  ASSERT_TRUE(m.transfer());
  EXPECT_EQ(m.transfer()->describe(), "glass_beads (60 trials)");
  m.add_trial({{60.0, 0.5, 500.0}, a.truth({60.0, 0.5, 500.0})});
  m.refit();
  ASSERT_TRUE(m.transfer());
  const auto path = std::filesystem::temp_directory_path() /
                    ("test_gpr_transfer_" +
                     std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + ".json");
  save_model(m, path);
  const GpModel loaded = load_model(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.transfer());
  EXPECT_EQ(loaded.transfer()->sources.size(), 1U);
  EXPECT_EQ(loaded.transfer()->sources[0].name, "glass_beads");
  EXPECT_EQ(loaded.transfer()->sources[0].trials, 60U);
  EXPECT_TRUE(loaded.transfer()->centre.isApprox(m.transfer()->centre));
  EXPECT_NEAR(loaded.predict(std::vector<double>{55.0, 0.6, 450.0}).mean_mg,
              m.predict(std::vector<double>{55.0, 0.6, 450.0}).mean_mg, 1e-9);
  // A plain model's file has no transfer.
  EXPECT_FALSE(model_to_json(mb).contains("transfer"));
  // Sources of another kind or mean function are refused.
  const GpModel scoop =
      GpModel::fit(spec_for_kind("scoop"), trials_of(ScoopMaterial{1.0, 1.6, 4.0}, "scoop", 20, 5),
                   ModelChoices{}, FitOptions{});
  EXPECT_THROW(learn_transfer_prior({&mb, &scoop}, {{"b", 60}, {"s", 20}}), UsageError);
  EXPECT_THROW(learn_transfer_prior({}, {}), UsageError);
}

}  // namespace
}  // namespace granular::gpr
