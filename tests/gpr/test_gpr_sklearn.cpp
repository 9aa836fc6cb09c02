// The GP against scikit-learn's GaussianProcessRegressor on the same data: fixed
// hyperparameters (mean and std to 1e-6 relative, and the log marginal likelihood, which
// also checks the exact replicate likelihood and the heteroscedastic noise), and fitted
// hyperparameters (our LML at least sklearn's minus 1e-3).
#include <gtest/gtest.h>

#include <cmath>

#include "granular/gpr/gp_model.hpp"
#include "sklearn_runner.hpp"
#include "synthetic.hpp"

namespace granular::gpr {
namespace {

using nlohmann::json;

json data_json(const std::vector<Trial>& trials, const std::vector<std::vector<double>>& test) {
  json x = json::array(), y = json::array();
  for (const auto& t : trials) {
    x.push_back(t.inputs);
    y.push_back(t.outcome_mg);
  }
  return json{{"X", x}, {"y", y}, {"X_test", test}};
}

std::vector<std::vector<double>> test_points() {
  std::vector<std::vector<double>> pts;
  for (int i = 0; i < 12; ++i) pts.push_back({0.5 + 0.5 * i, 800.0 + 210.0 * i});
  return pts;
}

void expect_relative(double ours, double theirs, double rel, const std::string& what) {
  EXPECT_LE(std::abs(ours - theirs), rel * std::max(std::abs(theirs), 1e-9))
      << what << ": ours " << ours << " sklearn " << theirs;
}

struct FixedCase {
  KernelKind kernel;
  MeanKind mean;
  NoiseKind noise;
  const char* name;
};

class FixedHyperparameters : public ::testing::TestWithParam<FixedCase> {};

TEST_P(FixedHyperparameters, MeanStdAndLikelihoodMatchSklearn) {
  const FixedCase c = GetParam();
  const ModelSpec spec = spec_for_kind("scoop");
  const auto trials = testing::scoop_trials(15, 3, 7, true);  // 15 inputs x 3 replicates
  ModelStructure st;
  st.kernel = c.kernel;
  st.mean.kind = c.mean;
  st.mean.input_index = 0;
  st.noise = c.noise;
  Hyperparameters h;
  h.signal_variance = 0.8;
  h.length_scales = Eigen::Vector2d(0.7, 1.3);
  h.noise_variance = 0.05;
  if (c.noise == NoiseKind::kLogLinear) h.noise_slopes = Eigen::Vector2d(0.2, 0.9);
  if (c.mean == MeanKind::kSigmoid) h.mean_parameters = Eigen::Vector3d(2.5, 1.7, 0.3);
  const GpModel model = GpModel::from_parts(
      spec, st, Scaling::from_trials(trials, c.mean == MeanKind::kZero), h, trials);
  EXPECT_EQ(model.groups().size(), 15U);

  json req = data_json(trials, test_points());
  req["mode"] = "fixed";
  req["kernel"] = std::string(to_string(c.kernel));
  req["mean"] = std::string(to_string(c.mean));
  req["mean_input"] = 0;
  req["signal_variance"] = h.signal_variance;
  req["length_scales"] = {h.length_scales[0], h.length_scales[1]};
  req["noise_variance"] = h.noise_variance;
  if (c.noise == NoiseKind::kLogLinear)
    req["noise_slopes"] = {h.noise_slopes[0], h.noise_slopes[1]};
  if (c.mean == MeanKind::kSigmoid) req["mean_parameters"] = {2.5, 1.7, 0.3};
  const json sk = testing::run_sklearn(req, c.name);

  const auto pts = test_points();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Prediction p = model.predict(pts[i]);
    expect_relative(p.gaussian_mean_mg, sk["mean"][i].get<double>(), 1e-6,
                    "mean at point " + std::to_string(i));
    expect_relative(p.latent_std_mg, sk["std"][i].get<double>(), 1e-6,
                    "std at point " + std::to_string(i));
  }
  // sklearn sees every trial separately; ours collapses replicates exactly.
  expect_relative(model.log_marginal_likelihood(), sk["lml"].get<double>(), 1e-8,
                  "log marginal likelihood");
}

INSTANTIATE_TEST_SUITE_P(
    Gpr, FixedHyperparameters,
    ::testing::Values(
        FixedCase{KernelKind::kSquaredExponential, MeanKind::kZero, NoiseKind::kHomoscedastic,
                  "se_zero"},
        FixedCase{KernelKind::kMatern52, MeanKind::kZero, NoiseKind::kLogLinear, "m52_zero_het"},
        FixedCase{KernelKind::kSquaredExponential, MeanKind::kSigmoid, NoiseKind::kLogLinear,
                  "se_sig_het"},
        FixedCase{KernelKind::kMatern52, MeanKind::kSigmoid, NoiseKind::kHomoscedastic, "m52_sig"}),
    [](const auto& tp) { return std::string(tp.param.name); });

class FittedHyperparameters : public ::testing::TestWithParam<KernelKind> {};

TEST_P(FittedHyperparameters, LikelihoodAtLeastSklearns) {
  const ModelSpec spec = spec_for_kind("scoop");
  const auto trials = testing::scoop_trials(30, 2, 11, false);
  ModelChoices choices;
  choices.kernel = GetParam();
  choices.mean = MeanKind::kZero;
  FitOptions fo;
  fo.starts = 4;
  fo.noise = NoiseChoice::kHomoscedastic;
  const GpModel model = GpModel::fit(spec, trials, choices, fo);
  json req = data_json(trials, {});
  req["mode"] = "fit";
  req["kernel"] = std::string(to_string(GetParam()));
  req["restarts"] = 3;  // 4 optimisations, as ours
  const json sk =
      testing::run_sklearn(req, std::string("fit_") + std::string(to_string(GetParam())));
  EXPECT_GE(model.log_marginal_likelihood(), sk["lml"].get<double>() - 1e-3)
      << "sklearn kernel " << sk["kernel"].get<std::string>()
      << ", ours terminated: " << model.fit_report().termination;
  EXPECT_FALSE(model.fit_report().termination.empty());
}

INSTANTIATE_TEST_SUITE_P(Gpr, FittedHyperparameters,
                         ::testing::Values(KernelKind::kSquaredExponential, KernelKind::kMatern52),
                         [](const auto& tp) { return std::string(to_string(tp.param)); });

}  // namespace
}  // namespace granular::gpr
