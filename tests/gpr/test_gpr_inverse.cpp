// The inverse solver on models whose answer is known analytically: the data follow the
// sigmoid mean exactly, so the GP mean is that sigmoid and its inverse is closed form; the
// noise falls with the acceleration, so the least-uncertain answer is at its upper bound.
#include <gtest/gtest.h>

#include <cmath>

#include "granular/common/errors.hpp"
#include "granular/gpr/inverse_solver.hpp"
#include "synthetic.hpp"

namespace granular::gpr {
namespace {

// Poured = K / (1 + exp(-B (a_s - x0))) in scaled units; sigmoid of the angle only.
struct PourTruth {
  GpModel model;
  double k_mg, b_per_deg, x0_deg;
  double mean(double angle) const { return k_mg / (1.0 + std::exp(-b_per_deg * (angle - x0_deg))); }
  double inverse(double target) const {
    return x0_deg + std::log(target / (k_mg - target)) / b_per_deg;
  }
};

PourTruth pour_model() {
  const ModelSpec spec = spec_for_kind("pour");
  std::vector<Trial> trials;
  for (int i = 0; i < 11; ++i) {
    for (int j = 0; j < 3; ++j)
      trials.push_back({{30.0 + 5.0 * i, 0.2 + 0.3 * j, 500.0 + 10.0 * (i % 3)}, 0.0});
  }
  Scaling sc = Scaling::from_trials(trials, false);
  sc.y_scale = 20.0;
  const double K = 5.0, B = 2.0, x0 = 0.1;  // scaled
  ModelStructure st;
  st.mean.kind = MeanKind::kSigmoid;
  st.mean.input_index = 0;
  st.noise = NoiseKind::kLogLinear;
  for (auto& t : trials) {
    const double as = (t.inputs[0] - sc.x_offset[0]) / sc.x_scale[0];
    t.outcome_mg = sc.y_scale * K / (1.0 + std::exp(-B * (as - x0)));
  }
  Hyperparameters h;
  h.signal_variance = 1e-6;  // latent uncertainty negligible: the std is the noise's
  h.length_scales = Eigen::Vector3d(1.0, 1.0, 1.0);
  h.noise_variance = 0.02;
  h.noise_slopes = Eigen::Vector3d(0.0, -1.0, 0.0);  // less noise at high acceleration
  h.mean_parameters = Eigen::Vector3d(K, B, x0);
  PourTruth t{GpModel::from_parts(spec, st, sc, h, trials), sc.y_scale * K, B / sc.x_scale[0],
              sc.x_offset[0] + x0 * sc.x_scale[0]};
  return t;
}

TEST(Inverse, PourFindsTheAnalyticAngleAtTheLeastNoisyAcceleration) {
  const PourTruth truth = pour_model();
  for (double target : {20.0, 50.0, 80.0}) {
    InverseRequest r;
    r.target_mg = target;
    r.fixed = {{"inscoop_mg", 510.0}};
    const InverseResult res = solve_inverse(truth.model, r);
    ASSERT_TRUE(res.reachable) << target;
    EXPECT_NEAR(res.inputs[0], truth.inverse(target), 0.01) << "angle for " << target;
    EXPECT_NEAR(res.inputs[1], 0.8, 1e-4) << "acceleration at its upper bound (training range)";
    EXPECT_DOUBLE_EQ(res.inputs[2], 510.0);
    EXPECT_LE(std::abs(res.residual_mg), 0.01);
    EXPECT_LE(std::abs(truth.model.predict(res.inputs).mean_mg - target), 0.01);
  }
}

TEST(Inverse, HonoursGivenBounds) {
  const PourTruth truth = pour_model();
  InverseRequest r;
  r.target_mg = 50.0;
  r.fixed = {{"inscoop_mg", 500.0}};
  r.bounds = {{"angle_deg", {40.0, 70.0}}, {"accel", {0.3, 0.6}}};
  const InverseResult res = solve_inverse(truth.model, r);
  ASSERT_TRUE(res.reachable);
  EXPECT_NEAR(res.inputs[1], 0.6, 1e-4);
  EXPECT_NEAR(res.inputs[0], truth.inverse(50.0), 0.01);
}

TEST(Inverse, UnreachableTargetGivesTheClosestReachableOutcome) {
  const PourTruth truth = pour_model();
  InverseRequest r;
  r.target_mg = truth.k_mg + 10.0;  // above the sigmoid's plateau
  r.fixed = {{"inscoop_mg", 500.0}};
  r.bounds = {{"angle_deg", {30.0, 60.0}}};
  const InverseResult res = solve_inverse(truth.model, r);
  EXPECT_FALSE(res.reachable);
  EXPECT_NEAR(res.inputs[0], 60.0, 1e-6);
  EXPECT_NEAR(res.closest_reachable_mg, truth.mean(60.0), 0.01);
  EXPECT_NEAR(res.residual_mg, truth.mean(60.0) - r.target_mg, 0.01);
}

TEST(Inverse, MaximumProbabilityWithinTolerance) {
  const PourTruth truth = pour_model();
  InverseRequest r;
  r.target_mg = 50.0;
  r.fixed = {{"inscoop_mg", 500.0}};
  const InverseResult min_std = solve_inverse(truth.model, r);
  r.objective = InverseObjective::kMaximiseProbabilityWithinTolerance;
  r.tolerance_mg = 1.0;
  const InverseResult prob = solve_inverse(truth.model, r);
  EXPECT_GE(prob.probability_within_tolerance, min_std.probability_within_tolerance - 1e-9);
  EXPECT_NEAR(prob.inputs[1], 0.8, 1e-3);
  EXPECT_NEAR(prob.mean_mg, 50.0, 0.05);  // symmetric noise: centred on the target
  // Known value: P(|N(0, s^2)| <= 1) with s the noise at the upper acceleration.
  const double s = prob.std_mg;
  EXPECT_NEAR(prob.probability_within_tolerance, std::erf(1.0 / (s * std::sqrt(2.0))), 1e-3);
}

TEST(Inverse, ScoopSolvesForTheScoreGivenTheContainer) {
  // One controllable input: the data are exactly the sigmoid mean in the score.
  const ModelSpec spec = spec_for_kind("scoop");
  std::vector<Trial> trials;
  for (int i = 0; i < 12; ++i) trials.push_back({{1.0 + 0.5 * i, 1000.0 + 1000.0 * (i % 3)}, 0.0});
  Scaling sc = Scaling::from_trials(trials, false);
  sc.y_scale = 40.0;
  for (auto& t : trials)
    t.outcome_mg =
        40.0 * 3.5 / (1.0 + std::exp(-1.5 * ((t.inputs[0] - sc.x_offset[0]) / sc.x_scale[0])));
  ModelStructure st;
  st.mean.kind = MeanKind::kSigmoid;
  Hyperparameters h;
  h.signal_variance = 0.5;
  h.length_scales = Eigen::Vector2d(1.0, 1.0);
  h.noise_variance = 0.01;
  h.mean_parameters = Eigen::Vector3d(3.5, 1.5, 0.0);
  const GpModel m = GpModel::from_parts(spec, st, sc, h, trials);
  InverseRequest r;
  r.target_mg = 100.0;
  r.fixed = {{"container_mg", 2000.0}};
  const InverseResult res = solve_inverse(m, r);
  ASSERT_TRUE(res.reachable);
  const double expected = sc.x_offset[0] + sc.x_scale[0] * std::log(100.0 / (140.0 - 100.0)) / 1.5;
  EXPECT_NEAR(res.inputs[0], expected, 0.01);
  EXPECT_LE(std::abs(m.predict(res.inputs).mean_mg - 100.0), 0.01);
}

TEST(Inverse, EveryReachableAnswerOfAFittedModelMeetsTheConstraint) {
  const GpModel m =
      GpModel::fit(spec_for_kind("scoop"), testing::scoop_trials(30, 2, 17, true), {}, {});
  int reachable = 0, unreachable = 0;
  for (double target = -5.0; target <= 180.0; target += 7.5) {
    for (double container : {1000.0, 2500.0}) {
      InverseRequest r;
      r.target_mg = target;
      r.fixed = {{"container_mg", container}};
      const InverseResult res = solve_inverse(m, r);
      EXPECT_GE(res.inputs[0], 1.0 - 1e-12);
      if (res.reachable) {
        ++reachable;
        EXPECT_LE(std::abs(m.predict(res.inputs).mean_mg - target), 0.01)
            << target << " " << container;
      } else {
        ++unreachable;
        // Nothing on a fine scan of the bounds reaches it either.
        const InputBounds b = default_bounds(m).at("score");
        const double lo = b.lower, hi = b.upper;
        double best = 1e300;
        for (int i = 0; i <= 400; ++i) {
          const double s = lo + (hi - lo) * i / 400.0;
          best = std::min(best,
                          std::abs(m.predict(std::vector<double>{s, container}).mean_mg - target));
        }
        EXPECT_GT(best, 0.01 - 1e-9) << target;
        EXPECT_LE(std::abs(res.residual_mg), best + 1e-6) << "closest reachable is the closest";
      }
    }
  }
  EXPECT_GT(reachable, 5);
  EXPECT_GT(unreachable, 2);
}

TEST(Inverse, BadRequestsNameTheInput) {
  const PourTruth truth = pour_model();
  InverseRequest r;
  r.target_mg = 50.0;
  try {
    solve_inverse(truth.model, r);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("inscoop_mg"), std::string::npos);
  }
  r.fixed = {{"inscoop_mg", 500.0}};
  r.bounds = {{"inscoop_mg", {1.0, 2.0}}};
  EXPECT_THROW(solve_inverse(truth.model, r), UsageError);
  r.bounds = {{"nozzle", {1.0, 2.0}}};
  EXPECT_THROW(solve_inverse(truth.model, r), UsageError);
}

}  // namespace
}  // namespace granular::gpr
