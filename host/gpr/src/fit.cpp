#include "granular/gpr/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "granular/gpr/halton.hpp"
#include "granular/gpr/nlopt_seam.hpp"

namespace granular::gpr {

namespace {

constexpr std::size_t kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};

struct Box {
  std::vector<double> lower, upper;        // hard bounds
  std::vector<double> start_lo, start_hi;  // where spread starts are drawn
};

Box make_box(const ModelStructure& s, const ReplicateGroups& g, const HyperparameterBounds& b) {
  const auto d = static_cast<std::size_t>(g.x.cols());
  Box box;
  auto add = [&](double lo, double hi, double slo, double shi) {
    box.lower.push_back(lo);
    box.upper.push_back(hi);
    box.start_lo.push_back(std::clamp(slo, lo, hi));
    box.start_hi.push_back(std::clamp(shi, lo, hi));
  };
  add(std::log(b.min_signal_variance), std::log(b.max_signal_variance), std::log(0.1),
      std::log(10.0));
  for (std::size_t j = 0; j < d; ++j) {
    add(std::log(b.min_length_scale), std::log(b.max_length_scale), std::log(0.1), std::log(10.0));
  }
  add(std::log(b.min_noise_variance), std::log(b.max_noise_variance), std::log(1e-3),
      std::log(1.0));
  if (s.noise == NoiseKind::kLogLinear) {
    for (std::size_t j = 0; j < d; ++j)
      add(-b.max_abs_noise_slope, b.max_abs_noise_slope, -1.0, 1.0);
  }
  const double ymax = g.mean.maxCoeff(), ymin = g.mean.minCoeff();
  const double yabs = std::max(std::abs(ymax), std::abs(ymin));
  if (s.mean.kind == MeanKind::kConstant) {
    add(ymin - 1.0, ymax + 1.0, ymin, ymax);
  } else if (s.mean.kind == MeanKind::kSigmoid) {
    const auto col = g.x.col(static_cast<Eigen::Index>(s.mean.input_index));
    const double xmin = col.minCoeff(), xmax = col.maxCoeff();
    add(0.0, 3.0 * yabs + 1.0, 0.5 * ymax, 1.5 * ymax + 0.1);
    add(-30.0, 30.0, -4.0, 4.0);
    add(xmin - 3.0, xmax + 3.0, xmin, xmax);
  }
  return box;
}

// A sensible first start: unit signal variance and length scales, noise 0.1, mean from data.
std::vector<double> default_start(const ModelStructure& s, const ReplicateGroups& g,
                                  const Box& box) {
  const auto d = static_cast<std::size_t>(g.x.cols());
  std::vector<double> t;
  t.push_back(0.0);
  for (std::size_t j = 0; j < d; ++j) t.push_back(0.0);
  t.push_back(std::log(0.1));
  if (s.noise == NoiseKind::kLogLinear) {
    for (std::size_t j = 0; j < d; ++j) t.push_back(0.0);
  }
  if (s.mean.kind == MeanKind::kConstant) {
    t.push_back(g.mean.mean());
  } else if (s.mean.kind == MeanKind::kSigmoid) {
    const auto col = g.x.col(static_cast<Eigen::Index>(s.mean.input_index));
    const double cx = col.mean(), cy = g.mean.mean();
    const double cov = ((col.array() - cx) * (g.mean.array() - cy)).sum();
    t.push_back(g.mean.maxCoeff());
    t.push_back(cov >= 0.0 ? 2.0 : -2.0);
    t.push_back(cx);
  }
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = std::clamp(t[i], box.lower[i], box.upper[i]);
  return t;
}

struct Single {
  std::vector<double> theta;
  double lml = -std::numeric_limits<double>::infinity();
  std::string termination;
  int evaluations = 0;
};

Single fit_structure(const ModelStructure& s, const ReplicateGroups& g, const FitOptions& o,
                     const std::vector<std::vector<double>>& extra_starts) {
  const Box box = make_box(s, g, o.bounds);
  std::vector<std::vector<double>> starts = extra_starts;
  starts.push_back(default_start(s, g, box));
  for (std::size_t k = 1; starts.size() < static_cast<std::size_t>(std::max(o.starts, 1)); ++k) {
    std::vector<double> t(box.lower.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double u = halton(k, kPrimes[i % std::size(kPrimes)]);
      t[i] = box.start_lo[i] + u * (box.start_hi[i] - box.start_lo[i]);
    }
    starts.push_back(std::move(t));
  }
  starts.resize(static_cast<std::size_t>(std::max(o.starts, 1)));

  const double o_join = o.join_distance;
  const ParameterPrior* prior = o.prior ? &*o.prior : nullptr;
  if (prior != nullptr &&
      (prior->mean.size() != static_cast<Eigen::Index>(box.lower.size()) ||
       prior->sd.size() != prior->mean.size() || !(prior->sd.array() > 0.0).all())) {
    throw std::invalid_argument("fit: the prior does not match the model's parameters");
  }
  // One workspace for every evaluation of every start: no m x m allocation per evaluation.
  LikelihoodWorkspace workspace;
  Eigen::VectorXd theta, gr;
  // Optima of earlier starts that converged; a later start reaching one stops there.
  std::vector<std::vector<double>> optima;
  bool joined = false;
  const Objective negative_lml = [&](const std::vector<double>& x, std::vector<double>& grad) {
    for (const auto& known : optima) {
      double dist = 0.0;
      for (std::size_t i = 0; i < x.size(); ++i) dist = std::max(dist, std::abs(x[i] - known[i]));
      if (dist < o_join) {
        joined = true;
        throw nlopt::forced_stop();  // caught by the seam; this start's best point is kept
      }
    }
    theta = Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
    double v;
    try {
      v = log_marginal_likelihood(s, g, theta, grad.empty() ? nullptr : &gr, workspace);
    } catch (const NumericalError&) {
      std::fill(grad.begin(), grad.end(), 0.0);
      return 1e300;
    }
    for (std::size_t i = 0; i < grad.size(); ++i) grad[i] = -gr[static_cast<Eigen::Index>(i)];
    if (prior != nullptr) {
      for (Eigen::Index i = 0; i < theta.size(); ++i) {
        const double z = (theta[i] - prior->mean[i]) / prior->sd[i];
        v -= 0.5 * z * z;
        if (!grad.empty()) grad[static_cast<std::size_t>(i)] += z / prior->sd[i];
      }
    }
    return -v;
  };

  Single best;
  for (auto& x0 : starts) {
    for (std::size_t i = 0; i < x0.size(); ++i)
      x0[i] = std::clamp(x0[i], box.lower[i], box.upper[i]);
    nlopt::opt opt = make_lbfgs(box.lower, box.upper, o.xtol_rel, o.max_evaluations_per_start,
                                o.vector_storage, o.ftol_rel);
    joined = false;
    OptimiseOutcome out = run_minimisation(opt, negative_lml, x0);
    if (joined) out.termination = "stopped: joined the optimum of an earlier start";
    const int c = out.nlopt_code;
    if (!joined && ((c >= 1 && c <= 4) || c == -1 || c == -4)) optima.push_back(out.x);
    best.evaluations += out.evaluations;
    if (-out.value > best.lml) {
      best.lml = -out.value;
      best.theta = out.x;
      best.termination = out.termination;
    }
  }
  return best;
}

double chi2_99(std::size_t dof) {
  constexpr double table[] = {6.635, 9.210, 11.345, 13.277, 15.086, 16.812};
  return table[std::min<std::size_t>(dof, 6) - 1];
}

}  // namespace

FitResult fit_hyperparameters(const ModelStructure& structure, const ReplicateGroups& groups,
                              const FitOptions& options) {
  const auto d = static_cast<std::size_t>(groups.x.cols());
  ModelStructure homo = structure;
  homo.noise = options.noise == NoiseChoice::kHeteroscedastic && !options.prior
                   ? NoiseKind::kLogLinear
                   : NoiseKind::kHomoscedastic;
  std::vector<std::vector<double>> initial;
  if (options.initial) {
    Hyperparameters h = *options.initial;
    if (homo.noise == NoiseKind::kLogLinear && h.noise_slopes.size() == 0) {
      h.noise_slopes = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(d));
    }
    const Eigen::VectorXd t = pack(homo, h);
    initial.emplace_back(t.data(), t.data() + t.size());
  }
  Single first = fit_structure(homo, groups, options, initial);
  FitResult result;
  result.structure = homo;
  result.report.evaluations = first.evaluations;
  result.report.starts = options.starts;
  if (!std::isfinite(first.lml))
    throw NumericalError("no start gave a finite log marginal likelihood");

  const bool try_hetero = options.noise == NoiseChoice::kAuto && !options.prior &&
                          groups.replicated_group_count() >= std::max<std::size_t>(3, d + 2);
  if (try_hetero) {
    ModelStructure hetero = structure;
    hetero.noise = NoiseKind::kLogLinear;
    // Start from the homoscedastic optimum with zero slopes, then spread points.
    Hyperparameters h0 =
        unpack(homo, d,
               Eigen::Map<const Eigen::VectorXd>(first.theta.data(),
                                                 static_cast<Eigen::Index>(first.theta.size())));
    h0.noise_slopes = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(d));
    const Eigen::VectorXd t0 = pack(hetero, h0);
    FitOptions o2 = options;
    o2.starts = std::max(2, options.starts / 2);
    Single second =
        fit_structure(hetero, groups, o2, {std::vector<double>(t0.data(), t0.data() + t0.size())});
    result.report.evaluations += second.evaluations;
    result.report.starts += o2.starts;
    result.report.heteroscedastic_lml_gain = second.lml - first.lml;
    if (2.0 * (second.lml - first.lml) > chi2_99(d)) {
      first = std::move(second);
      result.structure = hetero;
    }
  }
  result.hyperparameters =
      unpack(result.structure, d,
             Eigen::Map<const Eigen::VectorXd>(first.theta.data(),
                                               static_cast<Eigen::Index>(first.theta.size())));
  result.report.log_marginal_likelihood = first.lml;
  result.report.termination = first.termination;
  result.report.noise = result.structure.noise;
  return result;
}

}  // namespace granular::gpr
