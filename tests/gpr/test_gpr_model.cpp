// GP model internals through the public API: gradients against finite differences, the
// rectified (non-negative) predictive moments, replicates, online updates, refits, model
// files and CSV input.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/gpr/csv.hpp"
#include "granular/gpr/gp_model.hpp"
#include "granular/gpr/model_file.hpp"
#include "granular/gpr/nlopt_seam.hpp"
#include "synthetic.hpp"

namespace granular::gpr {
namespace {

ModelStructure structure(KernelKind k, MeanKind m, NoiseKind n) {
  ModelStructure s;
  s.kernel = k;
  s.mean.kind = m;
  s.mean.input_index = 0;
  s.noise = n;
  return s;
}

TEST(Likelihood, AnalyticGradientMatchesFiniteDifferences) {
  const auto trials = testing::scoop_trials(12, 3, 3, true);
  const Scaling sc = Scaling::from_trials(trials, false);
  const ReplicateGroups g = ReplicateGroups::from_trials(trials, sc);
  for (auto k : {KernelKind::kSquaredExponential, KernelKind::kMatern52}) {
    const ModelStructure s = structure(k, MeanKind::kSigmoid, NoiseKind::kLogLinear);
    Eigen::VectorXd theta(packed_size(s, 2));
    theta << 0.1, -0.3, 0.4, -2.0, 0.3, -0.5, 2.0, 1.5, 0.2;
    Eigen::VectorXd grad;
    log_marginal_likelihood(s, g, theta, &grad);
    for (Eigen::Index i = 0; i < theta.size(); ++i) {
      Eigen::VectorXd tp = theta, tm = theta;
      tp[i] += 1e-6;
      tm[i] -= 1e-6;
      const double fd = (log_marginal_likelihood(s, g, tp, nullptr) -
                         log_marginal_likelihood(s, g, tm, nullptr)) /
                        2e-6;
      EXPECT_NEAR(grad[i], fd, 1e-4 * std::max(1.0, std::abs(fd))) << "parameter " << i;
    }
  }
}

// OpenBLAS (Debian's libblas.so.3 with libopenblas0-pthread) starts a thread pool that
// spin-waits for work; beside other busy processes a 1.5 s fit took 25 s. The library's first
// LAPACK call leaves OpenBLAS with one thread (the matrices here are too small to share).
TEST(Likelihood, TheFirstFitLeavesOpenBlasWithOneThread) {
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr)
    GTEST_SKIP() << "OPENBLAS_NUM_THREADS is set: the environment decides";
  using GetThreads = int (*)();
  void* get = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  if (get == nullptr) GTEST_SKIP() << "the BLAS is not OpenBLAS: no thread pool";
  const auto trials = testing::scoop_trials(12, 3, 3, true);
  const Scaling sc = Scaling::from_trials(trials, false);
  const ReplicateGroups g = ReplicateGroups::from_trials(trials, sc);
  const ModelStructure s =
      structure(KernelKind::kMatern52, MeanKind::kSigmoid, NoiseKind::kLogLinear);
  Eigen::VectorXd theta(packed_size(s, 2));
  theta << 0.1, -0.3, 0.4, -2.0, 0.3, -0.5, 2.0, 1.5, 0.2;
  (void)log_marginal_likelihood(s, g, theta, nullptr);
  EXPECT_EQ(reinterpret_cast<GetThreads>(get)(), 1);
}

TEST(Likelihood, ReplicateCollapseEqualsLikelihoodOfAllTrials) {
  // Two trials at one input versus the same two trials at inputs 1e-9 apart (separate groups
  // with an almost singular kernel, handled by the noise): the same likelihood.
  std::vector<Trial> a = {{{1.0, 1000.0}, 5.0}, {{1.0, 1000.0}, 7.0}, {{3.0, 2000.0}, 40.0}};
  std::vector<Trial> b = a;
  b[1].inputs[0] += 1e-9;
  const Scaling sc = Scaling::from_trials(a, true);
  const ModelStructure s =
      structure(KernelKind::kSquaredExponential, MeanKind::kZero, NoiseKind::kHomoscedastic);
  Hyperparameters h;
  h.signal_variance = 1.0;
  h.length_scales = Eigen::Vector2d(1.0, 1.0);
  h.noise_variance = 0.1;
  const auto ga = ReplicateGroups::from_trials(a, sc), gb = ReplicateGroups::from_trials(b, sc);
  ASSERT_EQ(ga.size(), 2U);
  ASSERT_EQ(gb.size(), 3U);
  EXPECT_NEAR(log_marginal_likelihood(factorise(s, h, ga), ga),
              log_marginal_likelihood(factorise(s, h, gb), gb), 1e-6);
}

TEST(Prediction, GradientsMatchFiniteDifferences) {
  const auto trials = testing::scoop_trials(20, 2, 5, true);
  const ModelStructure s =
      structure(KernelKind::kMatern52, MeanKind::kSigmoid, NoiseKind::kLogLinear);
  Hyperparameters h;
  h.signal_variance = 0.5;
  h.length_scales = Eigen::Vector2d(0.8, 1.1);
  h.noise_variance = 0.02;
  h.noise_slopes = Eigen::Vector2d(0.3, 0.8);
  h.mean_parameters = Eigen::Vector3d(2.0, 1.5, 0.1);
  const GpModel m = GpModel::from_parts(spec_for_kind("scoop"), s,
                                        Scaling::from_trials(trials, false), h, trials);
  for (const auto& x : std::vector<std::vector<double>>{
           std::vector<double>{2.2, 1500.0}, {4.9, 2800.0}, {0.3, 900.0}}) {
    const Prediction p = m.predict(x, true);
    for (std::size_t j = 0; j < 2; ++j) {
      const double step = j == 0 ? 1e-5 : 1e-2;
      auto xp = x, xm = x;
      xp[j] += step;
      xm[j] -= step;
      const Prediction a = m.predict(xp), b = m.predict(xm);
      EXPECT_NEAR(p.dmean_dx[j], (a.mean_mg - b.mean_mg) / (2 * step),
                  1e-5 * std::max(1.0, std::abs(p.dmean_dx[j])));
      EXPECT_NEAR(p.dstd_dx[j], (a.std_mg - b.std_mg) / (2 * step),
                  1e-5 * std::max(1.0, std::abs(p.dstd_dx[j])));
      EXPECT_NEAR(p.dgaussian_std_dx[j], (a.gaussian_std_mg - b.gaussian_std_mg) / (2 * step),
                  1e-5);
    }
  }
}

TEST(Prediction, BatchEqualsPointByPoint) {
  // Matern, sigmoid mean, heteroscedastic noise; 300 points cross the 128-point blocks.
  const auto trials = testing::scoop_trials(20, 2, 6, true);
  const ModelStructure s =
      structure(KernelKind::kMatern52, MeanKind::kSigmoid, NoiseKind::kLogLinear);
  Hyperparameters h;
  h.signal_variance = 0.7;
  h.length_scales = Eigen::Vector2d(0.6, 1.3);
  h.noise_variance = 0.03;
  h.noise_slopes = Eigen::Vector2d(-0.2, 0.5);
  h.mean_parameters = Eigen::Vector3d(1.5, 2.0, -0.1);
  const GpModel m = GpModel::from_parts(spec_for_kind("scoop"), s,
                                        Scaling::from_trials(trials, false), h, trials);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> score(0.0, 6.0), container(500.0, 3500.0);
  std::vector<std::vector<double>> points;
  for (int i = 0; i < 300; ++i) points.push_back({score(rng), container(rng)});
  const std::vector<Prediction> batch = m.predict_batch(points);
  ASSERT_EQ(batch.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Prediction p = m.predict(points[i]);
    EXPECT_NEAR(batch[i].mean_mg, p.mean_mg, 1e-9 * std::max(1.0, std::abs(p.mean_mg))) << i;
    EXPECT_NEAR(batch[i].std_mg, p.std_mg, 1e-9 * std::max(1.0, p.std_mg)) << i;
    EXPECT_NEAR(batch[i].latent_std_mg, p.latent_std_mg, 1e-9 * std::max(1.0, p.latent_std_mg))
        << i;
    EXPECT_NEAR(batch[i].noise_std_mg, p.noise_std_mg, 1e-12 * std::max(1.0, p.noise_std_mg)) << i;
  }
  EXPECT_TRUE(m.predict_batch({}).empty());
  EXPECT_THROW(m.predict_batch({{1.0}}), UsageError);
}

void expect_batch_equals_point_by_point(const GpModel& m,
                                        const std::vector<std::vector<double>>& points) {
  const std::vector<Prediction> batch = m.predict_batch(points);
  ASSERT_EQ(batch.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Prediction p = m.predict(points[i]);
    EXPECT_NEAR(batch[i].mean_mg, p.mean_mg, 1e-9 * std::max(1.0, std::abs(p.mean_mg))) << i;
    EXPECT_NEAR(batch[i].std_mg, p.std_mg, 1e-9 * std::max(1.0, p.std_mg)) << i;
    EXPECT_NEAR(batch[i].gaussian_mean_mg, p.gaussian_mean_mg,
                1e-9 * std::max(1.0, std::abs(p.gaussian_mean_mg)))
        << i;
    EXPECT_NEAR(batch[i].latent_std_mg, p.latent_std_mg, 1e-9 * std::max(1.0, p.latent_std_mg))
        << i;
  }
}

TEST(Prediction, BatchOfSquaredExponentialEqualsPointByPointAtEverySize) {
  // Pour-like model with a sigmoid mean on the angle; batches of 0, 1, 2, 127, 128, 129 and
  // 400 points (block edges), points at training inputs (var near 0) and far outside.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> angle(30.0, 80.0), accel(0.2, 1.0), inscoop(400.0, 700.0);
  std::normal_distribution<double> noise(0.0, 1.5);
  std::vector<Trial> trials;
  for (int i = 0; i < 60; ++i) {
    const double a = angle(rng), c = accel(rng), s = inscoop(rng);
    trials.push_back({{a, c, s}, 0.3 * s / (1.0 + std::exp(-0.15 * (a - 55.0))) + noise(rng)});
  }
  Hyperparameters h;
  h.signal_variance = 0.4;
  h.length_scales = Eigen::Vector3d(0.9, 1.6, 1.2);
  h.noise_variance = 0.002;
  h.mean_parameters = Eigen::Vector3d(1.8, 3.0, 0.1);
  GpModel m = GpModel::from_parts(
      spec_for_kind("pour"),
      structure(KernelKind::kSquaredExponential, MeanKind::kSigmoid, NoiseKind::kHomoscedastic),
      Scaling::from_trials(trials, false), h, trials);
  std::vector<std::vector<double>> points;
  for (int i = 0; i < 400; ++i) points.push_back({angle(rng), accel(rng), inscoop(rng)});
  points[3] = trials[5].inputs;
  points[200] = {10.0, 2.0, 100.0};
  for (std::size_t size : {0U, 1U, 2U, 127U, 128U, 129U, 400U}) {
    SCOPED_TRACE(size);
    expect_batch_equals_point_by_point(
        m, std::vector<std::vector<double>>(points.begin(),
                                            points.begin() + static_cast<std::ptrdiff_t>(size)));
  }
  // The matrix form (points as columns) gives the same predictions, and so does a model
  // grown by online additions (its factor extended row by row).
  Eigen::MatrixXd columns(3, 5);
  for (std::size_t b = 0; b < 5; ++b) {
    for (std::size_t j = 0; j < 3; ++j)
      columns(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(b)) = points[b][j];
  }
  const std::vector<Prediction> from_columns = m.predict_batch(columns);
  ASSERT_EQ(from_columns.size(), 5U);
  for (std::size_t b = 0; b < 5; ++b) {
    EXPECT_NEAR(from_columns[b].mean_mg, m.predict(points[b]).mean_mg, 1e-9);
    EXPECT_NEAR(from_columns[b].std_mg, m.predict(points[b]).std_mg, 1e-9);
  }
  EXPECT_TRUE(m.predict_batch(Eigen::MatrixXd(3, 0)).empty());
  EXPECT_THROW(m.predict_batch(Eigen::MatrixXd(2, 4)), UsageError);
  m.add_trial({{50.0, 0.5, 500.0}, 40.0});
  m.add_trial(trials[0]);
  expect_batch_equals_point_by_point(m, points);
}

TEST(Prediction, RectifiedMomentsAreThoseOfMaxZeroY) {
  // Against a direct numerical integration of max(0, y), y ~ N(mu, s^2).
  for (const auto& [mu, s] : {std::pair{3.0, 2.0}, {-1.0, 2.0}, {0.0, 5.0}, {50.0, 3.0}}) {
    double e = 0.0, e2 = 0.0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const double y = mu - 12.0 * s + 24.0 * s * (i + 0.5) / n;
      const double w =
          std::exp(-0.5 * ((y - mu) / s) * ((y - mu) / s)) / (s * std::sqrt(2 * pi)) * 24.0 * s / n;
      e += std::max(y, 0.0) * w;
      e2 += std::max(y, 0.0) * std::max(y, 0.0) * w;
    }
    const RectifiedMoments r = rectified_moments(mu, s);
    EXPECT_NEAR(r.mean, e, 1e-6);
    EXPECT_NEAR(r.std, std::sqrt(e2 - e * e), 1e-6);
    EXPECT_GE(r.mean, 0.0);
  }
}

TEST(Prediction, MeanIsNeverNegativeWhereTheDataAreNearZero) {
  std::vector<Trial> trials;
  for (int i = 0; i < 20; ++i)
    trials.push_back({{1.0 + 0.25 * i, 1000.0 + 100.0 * (i % 3)}, i < 10 ? 0.0 : 5.0 * (i - 9)});
  const GpModel m = GpModel::fit(spec_for_kind("scoop"), trials, {}, {});
  for (double score = -3.0; score < 8.0; score += 0.25) {
    const Prediction p = m.predict(std::vector<double>{score, 1100.0});
    EXPECT_GE(p.mean_mg, 0.0);
    EXPECT_GT(p.std_mg, 0.0);
  }
}

TEST(Fit, HeteroscedasticNoiseIsChosenOnlyWhenReplicatesShowIt) {
  const ModelSpec spec = spec_for_kind("scoop");
  const GpModel het = GpModel::fit(spec, testing::scoop_trials(18, 4, 21, true), {}, {});
  EXPECT_EQ(het.structure().noise, NoiseKind::kLogLinear)
      << het.fit_report().heteroscedastic_lml_gain;
  EXPECT_GT(het.predict(std::vector<double>{3.0, 3000.0}).noise_std_mg,
            2.0 * het.predict(std::vector<double>{3.0, 1000.0}).noise_std_mg);
  const GpModel homo = GpModel::fit(spec, testing::scoop_trials(18, 4, 22, false), {}, {});
  EXPECT_EQ(homo.structure().noise, NoiseKind::kHomoscedastic)
      << homo.fit_report().heteroscedastic_lml_gain;
  EXPECT_FALSE(homo.fit_report().termination.empty());
  EXPECT_TRUE(std::isfinite(homo.fit_report().log_marginal_likelihood));
}

TEST(Fit, SigmoidMeanRecoversTheTrend) {
  std::vector<Trial> trials;
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int i = 0; i < 40; ++i) {
    const double a = 30.0 + 50.0 * i / 39.0;
    trials.push_back({{a, 0.4, 500.0 + 5.0 * (i % 7)},
                      100.0 / (1.0 + std::exp(-0.2 * (a - 50.0))) + noise(rng)});
  }
  const GpModel m = GpModel::fit(spec_for_kind("pour"), trials, {}, {});
  EXPECT_NEAR(m.predict(std::vector<double>{50.0, 0.4, 510.0}).mean_mg, 50.0, 2.0);
  EXPECT_NEAR(m.predict(std::vector<double>{75.0, 0.4, 510.0}).mean_mg,
              100.0 / (1.0 + std::exp(-5.0)), 2.0);
}

TEST(Online, AddingTrialsEqualsRebuildingWithTheSameHyperparameters) {
  const ModelSpec spec = spec_for_kind("scoop");
  auto trials = testing::scoop_trials(25, 1, 9, false);
  const std::vector<Trial> first(trials.begin(), trials.begin() + 20);
  const ModelStructure s =
      structure(KernelKind::kSquaredExponential, MeanKind::kSigmoid, NoiseKind::kLogLinear);
  Hyperparameters h;
  h.signal_variance = 0.7;
  h.length_scales = Eigen::Vector2d(0.9, 1.2);
  h.noise_variance = 0.03;
  h.noise_slopes = Eigen::Vector2d(0.1, 0.4);
  h.mean_parameters = Eigen::Vector3d(2.0, 1.0, 0.0);
  const Scaling sc = Scaling::from_trials(first, false);
  GpModel online = GpModel::from_parts(spec, s, sc, h, first);
  std::vector<Trial> all = first;
  for (int i = 20; i < 25; ++i) {  // new inputs
    online.add_trial(trials[static_cast<std::size_t>(i)]);
    all.push_back(trials[static_cast<std::size_t>(i)]);
  }
  for (int i = 0; i < 4; ++i) {  // replicates of known inputs (rank-1 downdates)
    Trial t = all[static_cast<std::size_t>(3 * i)];
    t.outcome_mg += 1.5 * (i - 1.5);
    online.add_trial(t);
    all.push_back(t);
  }
  const GpModel rebuilt = GpModel::from_parts(spec, s, sc, h, all);
  EXPECT_EQ(online.groups().size(), 25U);
  EXPECT_NEAR(online.log_marginal_likelihood(), rebuilt.log_marginal_likelihood(), 1e-8);
  for (const auto& x :
       std::vector<std::vector<double>>{std::vector<double>{2.0, 1200.0}, {5.5, 2900.0}}) {
    const Prediction a = online.predict(x), b = rebuilt.predict(x);
    EXPECT_NEAR(a.mean_mg, b.mean_mg, 1e-8);
    EXPECT_NEAR(a.std_mg, b.std_mg, 1e-8);
  }
}

TEST(Online, RefitOnScheduleAndOnDemand) {
  const ModelSpec spec = spec_for_kind("scoop");
  auto trials = testing::scoop_trials(24, 1, 13, false);
  FitOptions fo;
  fo.starts = 2;
  GpModel m = GpModel::fit(spec, {trials.begin(), trials.begin() + 16}, {}, fo);
  m.set_refit_schedule(4, fo);
  const double before = m.hyperparameters().signal_variance;
  for (int i = 16; i < 20; ++i) m.add_trial(trials[static_cast<std::size_t>(i)]);
  EXPECT_NE(m.hyperparameters().signal_variance, before);  // refitted after the 4th
  const double lml_before = m.log_marginal_likelihood();
  m.add_trial(trials[20]);
  const FitReport& r = m.refit(fo);
  EXPECT_EQ(m.trials().size(), 21U);
  EXPECT_TRUE(std::isfinite(r.log_marginal_likelihood));
  EXPECT_NE(lml_before, r.log_marginal_likelihood);
}

TEST(ModelFile, RoundTripGivesTheSamePredictions) {
  const GpModel m =
      GpModel::fit(spec_for_kind("scoop"), testing::scoop_trials(15, 2, 1, true), {}, {});
  const auto path = std::filesystem::temp_directory_path() /
                    ("gpr_model_" + std::to_string(::getpid()) + ".json");
  save_model(m, path);
  const GpModel back = load_model(path);
  std::filesystem::remove(path);
  const std::vector<double> x{3.3, 2100.0};
  EXPECT_DOUBLE_EQ(m.predict(x).mean_mg, back.predict(x).mean_mg);
  EXPECT_DOUBLE_EQ(m.predict(x).std_mg, back.predict(x).std_mg);
  EXPECT_EQ(back.structure().noise, m.structure().noise);
}

TEST(ModelFile, RefusesAnotherVersionAndMissingFields) {
  const GpModel m =
      GpModel::fit(spec_for_kind("pour"),
                   {{{30, 0.4, 500}, 10}, {{50, 0.4, 500}, 50}, {{70, 0.5, 520}, 90}}, {}, {});
  nlohmann::json j = model_to_json(m);
  auto message = [](const nlohmann::json& v) {
    try {
      model_from_json(v);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json v2 = j;
  v2["version"] = 2;
  EXPECT_NE(message(v2).find("version 2 is not supported"), std::string::npos) << message(v2);
  nlohmann::json missing = j;
  missing["hyperparameters"].erase("length_scales");
  EXPECT_NE(message(missing).find("hyperparameters.length_scales"), std::string::npos)
      << message(missing);
  nlohmann::json wrong = j;
  wrong["scaling"]["x_scale"] = {1.0};
  EXPECT_NE(message(wrong).find("scaling"), std::string::npos) << message(wrong);
  EXPECT_EQ(message(j), "no error");
}

TEST(Csv, ReadsColumnsByNameAndNamesErrors) {
  const ModelSpec spec = spec_for_kind("pour");
  std::istringstream ok(
      "angle_deg,inscoop_mg,accel,poured_mg,note\n25,584.0,0.4,100.2,x\r\n\n26,656.3,0.4,118.3,"
      "y\n");
  const auto t = read_trials_csv(ok, spec, "ok.csv");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t[0].inputs, (std::vector<double>{25, 0.4, 584.0}));
  EXPECT_DOUBLE_EQ(t[1].outcome_mg, 118.3);
  auto error = [&](const std::string& text) {
    std::istringstream in(text);
    try {
      read_trials_csv(in, spec, "bad.csv");
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("angle_deg,inscoop_mg,poured_mg\n1,2,3\n"), "bad.csv: missing column 'accel'");
  EXPECT_EQ(error("angle_deg,inscoop_mg,accel,poured_mg\n1,2,3,4\n1,2,x3,4\n"),
            "bad.csv line 3: column 'accel': 'x3' is not a number");
  EXPECT_EQ(error("angle_deg,inscoop_mg,accel,poured_mg\n1,2\n"),
            "bad.csv line 2: column 'accel': missing value");
}

TEST(NloptSeam, AFailureInsideTheOptimiserKeepsTheBestPoint) {
  // The objective gives up like NLopt's line search does ("nlopt failure" thrown out of
  // optimize()): the seam reports it as text and returns the best point evaluated.
  int calls = 0;
  double lowest = 1e300;
  const Objective f = [&](const std::vector<double>& x, std::vector<double>& g) {
    if (++calls > 2) throw std::runtime_error("nlopt failure");
    if (!g.empty()) g[0] = 2.0 * (x[0] - 1.0);
    lowest = std::min(lowest, (x[0] - 1.0) * (x[0] - 1.0));
    return (x[0] - 1.0) * (x[0] - 1.0);
  };
  nlopt::opt opt = make_lbfgs({-10.0}, {10.0}, 1e-12, 1000);
  const OptimiseOutcome out = run_minimisation(opt, f, {7.0});
  EXPECT_EQ(out.nlopt_code, -1);
  EXPECT_NE(out.termination.find("nlopt failure"), std::string::npos) << out.termination;
  EXPECT_EQ(out.evaluations, 2);
  EXPECT_DOUBLE_EQ(out.value, lowest);  // the best of the points evaluated
  EXPECT_DOUBLE_EQ(out.value, (out.x[0] - 1.0) * (out.x[0] - 1.0));
  // A normal run converges and says so.
  calls = -1000;
  nlopt::opt opt2 = make_lbfgs({-10.0}, {10.0}, 1e-10, 1000);
  const OptimiseOutcome ok = run_minimisation(opt2, f, {7.0});
  EXPECT_TRUE(ok.ok()) << ok.termination;
  EXPECT_NEAR(ok.x[0], 1.0, 1e-6);
}

TEST(Errors, BadTrialsAreRefused) {
  EXPECT_THROW(GpModel::fit(spec_for_kind("scoop"), {{{1.0}, 2.0}, {{2.0}, 3.0}}, {}, {}),
               UsageError);
  EXPECT_THROW(GpModel::fit(spec_for_kind("scoop"), {{{1.0, 2.0}, 2.0}}, {}, {}), UsageError);
  EXPECT_THROW(spec_for_kind("sweep"), UsageError);
}

}  // namespace
}  // namespace granular::gpr
