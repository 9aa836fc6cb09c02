#include "granular/gpr/inverse_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "granular/common/errors.hpp"
#include "granular/gpr/halton.hpp"
#include "granular/gpr/nlopt_seam.hpp"

namespace granular::gpr {

std::map<std::string, InputBounds> default_bounds(const GpModel& model) {
  std::map<std::string, InputBounds> out;
  const auto& spec = model.spec();
  for (std::size_t j = 0; j < spec.input_count(); ++j) {
    if (!spec.controllable[j]) continue;
    if (spec.input_names[j] == "angle_deg") {
      out[spec.input_names[j]] = {30.0, 80.0};
    } else {
      const auto [lo, hi] = model.input_range(j);
      out[spec.input_names[j]] = {lo, hi > lo ? hi : lo + 1.0};
    }
  }
  return out;
}

namespace {

double normal_cdf(double z) {
  return 0.5 * std::erfc(-z / std::numbers::sqrt2);
}
double normal_pdf(double z) {
  return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi);
}

// Predictions in the unit box u in [0,1]^k of the free inputs.
class Problem {
 public:
  Problem(const GpModel& model, std::vector<double> base, std::vector<std::size_t> free,
          std::vector<InputBounds> bounds, double target, double tolerance)
      : model_(model),
        base_(std::move(base)),
        free_(std::move(free)),
        bounds_(std::move(bounds)),
        target_(target),
        tolerance_(tolerance) {}

  std::size_t dim() const { return free_.size(); }
  std::vector<double> inputs(const std::vector<double>& u) const {
    std::vector<double> x = base_;
    for (std::size_t i = 0; i < free_.size(); ++i) {
      x[free_[i]] =
          bounds_[i].lower + std::clamp(u[i], 0.0, 1.0) * (bounds_[i].upper - bounds_[i].lower);
    }
    return x;
  }
  const Prediction& at(const std::vector<double>& u) {
    if (u != last_u_) {
      last_ = model_.predict(inputs(u), true);
      last_u_ = u;
      ++evaluations;
    }
    return last_;
  }
  double residual(const std::vector<double>& u) { return at(u).mean_mg - target_; }
  // The residual without gradients (cheaper), for scanning.
  double scan_residual(const std::vector<double>& u) {
    ++evaluations;
    return model_.predict(inputs(u), false).mean_mg - target_;
  }
  void residual_gradient(const std::vector<double>& u, std::vector<double>& g) {
    const Prediction& p = at(u);
    for (std::size_t i = 0; i < dim(); ++i) g[i] = p.dmean_dx[free_[i]] * width(i);
  }
  double std_mg(const std::vector<double>& u, std::vector<double>& g) {
    const Prediction& p = at(u);
    for (std::size_t i = 0; i < g.size(); ++i) g[i] = p.dstd_dx[free_[i]] * width(i);
    return p.std_mg;
  }
  // P(|max(0, y) - target| <= tol), y ~ N(mu, s); and its gradient.
  double probability(const std::vector<double>& u, std::vector<double>* g) {
    const Prediction& p = at(u);
    const double mu = p.gaussian_mean_mg, s = std::max(p.gaussian_std_mg, 1e-12);
    const double zh = (target_ + tolerance_ - mu) / s, zl = (target_ - tolerance_ - mu) / s;
    const bool includes_zero = target_ - tolerance_ <= 0.0;
    const double prob = normal_cdf(zh) - (includes_zero ? 0.0 : normal_cdf(zl));
    if (g != nullptr) {
      const double dmu = -(normal_pdf(zh) - (includes_zero ? 0.0 : normal_pdf(zl))) / s;
      const double ds = -(normal_pdf(zh) * zh - (includes_zero ? 0.0 : normal_pdf(zl) * zl)) / s;
      for (std::size_t i = 0; i < dim(); ++i) {
        (*g)[i] =
            (dmu * p.dgaussian_mean_dx[free_[i]] + ds * p.dgaussian_std_dx[free_[i]]) * width(i);
      }
    }
    return prob;
  }
  // Newton steps onto mean = target along the mean's gradient, staying in the box.
  std::vector<double> project(std::vector<double> u, int iterations = 8) {
    std::vector<double> g(dim());
    for (int it = 0; it < iterations; ++it) {
      const double h = residual(u);
      if (std::abs(h) <= 1e-3 * tolerance_) break;
      residual_gradient(u, g);
      double g2 = 0.0;
      for (double v : g) g2 += v * v;
      if (g2 < 1e-300) break;
      for (std::size_t i = 0; i < dim(); ++i) u[i] = std::clamp(u[i] - h * g[i] / g2, 0.0, 1.0);
    }
    return u;
  }
  bool feasible(const std::vector<double>& u) { return std::abs(residual(u)) <= tolerance_; }

  int evaluations = 0;

 private:
  double width(std::size_t i) const { return bounds_[i].upper - bounds_[i].lower; }
  const GpModel& model_;
  std::vector<double> base_;
  std::vector<std::size_t> free_;
  std::vector<InputBounds> bounds_;
  double target_, tolerance_;
  std::vector<double> last_u_;
  Prediction last_;
};

double constraint_trampoline(unsigned n, const double* x, double* grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  const std::vector<double> u(x, x + n);
  if (grad != nullptr) {
    std::vector<double> g(n);
    p->residual_gradient(u, g);
    std::copy(g.begin(), g.end(), grad);
  }
  return p->residual(u);
}

std::vector<std::vector<double>> scan_points(std::size_t k) {
  std::vector<std::vector<double>> pts;
  if (k == 1) {
    for (int i = 0; i <= 24; ++i) pts.push_back({i / 24.0});
    return pts;
  }
  constexpr std::size_t primes[] = {2, 3, 5, 7, 11, 13};
  const std::size_t count = 48 * k;
  for (std::size_t c = 0; c < (1U << k); ++c) {  // corners
    std::vector<double> u(k);
    for (std::size_t i = 0; i < k; ++i) u[i] = (c >> i) & 1U ? 1.0 : 0.0;
    pts.push_back(u);
  }
  for (std::size_t n = 1; n <= count; ++n) {
    std::vector<double> u(k);
    for (std::size_t i = 0; i < k; ++i) u[i] = halton(n, primes[i % 6]);
    pts.push_back(u);
  }
  return pts;
}

}  // namespace

InverseResult solve_inverse(const GpModel& model, const InverseRequest& request) {
  const ModelSpec& spec = model.spec();
  if (!std::isfinite(request.target_mg)) throw UsageError("target is not finite");
  std::vector<double> base(spec.input_count(), std::numeric_limits<double>::quiet_NaN());
  std::vector<bool> pinned(spec.input_count(), false);
  for (const auto& [name, value] : request.fixed) {
    const std::size_t j = spec.input_index(name);
    if (!std::isfinite(value)) throw UsageError("fixed input " + name + " is not finite");
    base[j] = value;
    pinned[j] = true;
  }
  const auto defaults = default_bounds(model);
  for (const auto& [name, b] : request.bounds) {
    const std::size_t j = spec.input_index(name);
    if (pinned[j] || !spec.controllable[j]) {
      throw UsageError("bounds given for " + name + ", which is not a free input here");
    }
    if (!std::isfinite(b.lower) || !std::isfinite(b.upper) || !(b.lower <= b.upper)) {
      throw UsageError("bounds of " + name + " must be finite with lower <= upper");
    }
  }
  std::vector<std::size_t> free;
  std::vector<InputBounds> bounds;
  for (std::size_t j = 0; j < spec.input_count(); ++j) {
    if (pinned[j]) continue;
    if (!spec.controllable[j]) {
      throw UsageError("input " + spec.input_names[j] +
                       " is not controllable: give its value with --fix " + spec.input_names[j] +
                       "=VALUE");
    }
    const auto it = request.bounds.find(spec.input_names[j]);
    free.push_back(j);
    bounds.push_back(it != request.bounds.end() ? it->second : defaults.at(spec.input_names[j]));
  }

  Problem problem(model, base, free, bounds, request.target_mg, request.constraint_tolerance_mg);
  const std::size_t k = problem.dim();
  InverseResult result;
  auto finish = [&](const std::vector<double>& u, const std::string& method) {
    const Prediction& p = problem.at(u);
    result.inputs = problem.inputs(u);
    result.mean_mg = p.mean_mg;
    result.std_mg = p.std_mg;
    result.residual_mg = p.mean_mg - request.target_mg;
    Problem prob(model, base, free, bounds, request.target_mg, request.tolerance_mg);
    result.probability_within_tolerance = prob.probability(u, nullptr);
    if (result.reachable) result.closest_reachable_mg = p.mean_mg;
    result.method = method;
    result.evaluations = problem.evaluations;
    return result;
  };
  if (k == 0) {
    result.reachable = std::abs(problem.residual({})) <= request.constraint_tolerance_mg;
    result.closest_reachable_mg = problem.at({}).mean_mg;
    return finish({}, "prediction (no free inputs)");
  }

  // 1. Scan, project onto the constraint, find the closest reachable outcome.
  std::vector<std::vector<double>> pts = scan_points(k);
  std::vector<std::pair<double, std::vector<double>>> scored;
  for (auto& u : pts) scored.emplace_back(std::abs(problem.scan_residual(u)), u);
  std::sort(scored.begin(), scored.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  const std::size_t n_project =
      std::min(scored.size(), static_cast<std::size_t>(2 * request.starts));
  std::vector<std::vector<double>> feasible_points;
  std::vector<double> closest = scored.front().second;
  double closest_abs = scored.front().first;
  for (std::size_t i = 0; i < n_project; ++i) {
    std::vector<double> u = problem.project(scored[i].second);
    const double a = std::abs(problem.residual(u));
    if (a < closest_abs) {
      closest_abs = a;
      closest = u;
    }
    if (problem.feasible(u)) feasible_points.push_back(u);
  }
  if (feasible_points.empty()) {
    // Minimise (mean - target)^2 from the best scan points.
    const Objective sq = [&](const std::vector<double>& u, std::vector<double>& g) {
      const double h = problem.residual(u);
      if (!g.empty()) {
        problem.residual_gradient(u, g);
        for (double& v : g) v *= 2.0 * h;
      }
      return h * h;
    };
    for (std::size_t i = 0; i < std::min<std::size_t>(3, scored.size()); ++i) {
      nlopt::opt opt =
          make_lbfgs(std::vector<double>(k, 0.0), std::vector<double>(k, 1.0), 1e-10, 200);
      const OptimiseOutcome out = run_minimisation(opt, sq, scored[i].second);
      for (const auto& u : {out.x, problem.project(out.x)}) {
        if (std::abs(problem.residual(u)) < closest_abs) {
          closest_abs = std::abs(problem.residual(u));
          closest = u;
        }
      }
    }
    if (closest_abs > request.constraint_tolerance_mg) {
      result.reachable = false;
      result.closest_reachable_mg = problem.at(closest).mean_mg;
      return finish(closest, "closest reachable (target outside the reachable range)");
    }
    feasible_points.push_back(closest);
  }
  result.reachable = true;

  // 2. Starts: the feasible points with the lowest std.
  std::vector<double> g(k);
  std::sort(feasible_points.begin(), feasible_points.end(), [&](const auto& a, const auto& b) {
    std::vector<double> ga(k);
    return problem.std_mg(a, ga) < problem.std_mg(b, ga);
  });
  if (feasible_points.size() > static_cast<std::size_t>(request.starts)) {
    feasible_points.resize(static_cast<std::size_t>(request.starts));
  }
  std::vector<double> best = feasible_points.front();
  std::string best_method = "projected scan point";
  double best_value = problem.std_mg(best, g);

  const std::vector<double> lo(k, 0.0), hi(k, 1.0);
  const auto feasible = [&](const std::vector<double>& u) { return problem.feasible(u); };
  auto consider = [&](const std::vector<double>& u_raw, const std::string& method, double value) {
    const std::vector<double> u = problem.project(u_raw);
    if (!problem.feasible(u)) return;
    const double v =
        request.objective == InverseObjective::kMinimiseStd ? problem.std_mg(u, g) : value;
    if (v < best_value) {
      best_value = v;
      best = u;
      best_method = method;
    }
  };

  if (request.objective == InverseObjective::kMinimiseStd) {
    const Objective std_objective = [&](const std::vector<double>& u, std::vector<double>& gr) {
      std::vector<double> tmp(k);
      const double v = problem.std_mg(u, tmp);
      if (!gr.empty()) gr = tmp;
      return v;
    };
    for (const auto& start : feasible_points) {
      nlopt::opt auglag = make_auglag_lbfgs(lo, hi, &constraint_trampoline, &problem,
                                            1e-2 * request.constraint_tolerance_mg);
      const OptimiseOutcome a = run_minimisation(auglag, std_objective, start, feasible);
      consider(a.x, "auglag+lbfgs", a.value);
      if (request.cross_check_slsqp) {
        nlopt::opt slsqp(nlopt::LD_SLSQP, static_cast<unsigned>(k));
        slsqp.set_lower_bounds(lo);
        slsqp.set_upper_bounds(hi);
        slsqp.set_xtol_rel(1e-8);
        slsqp.set_maxeval(100);
        slsqp.add_equality_constraint(&constraint_trampoline, &problem,
                                      1e-2 * request.constraint_tolerance_mg);
        const OptimiseOutcome s = run_minimisation(slsqp, std_objective, start, feasible);
        consider(s.x, "slsqp", s.value);
      }
    }
    return finish(best, best_method);
  }

  // Probability objective: maximise P(|outcome - target| <= tolerance), no mean constraint.
  Problem prob(model, base, free, bounds, request.target_mg, request.tolerance_mg);
  const Objective neg_p = [&](const std::vector<double>& u, std::vector<double>& gr) {
    return -prob.probability(u, gr.empty() ? nullptr : &gr);
  };
  auto negate_grad = [&](const std::vector<double>& u, std::vector<double>& gr) {
    const double v = neg_p(u, gr);
    for (double& x : gr) x = -x;
    return v;
  };
  std::vector<double> pbest = best;
  double pbest_value = -prob.probability(best, nullptr);
  for (const auto& start : feasible_points) {
    nlopt::opt opt = make_lbfgs(lo, hi, 1e-10, 300);
    const OptimiseOutcome out = run_minimisation(opt, negate_grad, start);
    if (out.value < pbest_value) {
      pbest_value = out.value;
      pbest = out.x;
    }
  }
  problem.evaluations += prob.evaluations;
  return finish(pbest, "lbfgs (maximum probability within tolerance)");
}

}  // namespace granular::gpr
