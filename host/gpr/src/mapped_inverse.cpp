// The min-std inverse over decision variables the inputs are functions of (mapped_inverse.hpp).
#include "granular/gpr/mapped_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "granular/common/errors.hpp"
#include "granular/gpr/nlopt_seam.hpp"

namespace granular::gpr {

namespace {

// The decision in the unit box v in [0,1]^k; every evaluation goes through here.
class MappedProblem {
 public:
  MappedProblem(const GpModel& model, const MappedInverseRequest& request)
      : model_(model), request_(request), k_(request.bounds.size()) {}

  std::size_t dim() const { return k_; }
  std::vector<double> decision(const std::vector<double>& v) const {
    std::vector<double> u(k_);
    for (std::size_t i = 0; i < k_; ++i) {
      const InputBounds& b = request_.bounds[i];
      u[i] = b.lower + std::clamp(v[i], 0.0, 1.0) * (b.upper - b.lower);
    }
    return u;
  }
  /// The prediction at v and, per decision variable (unit box), the gradients of its mean
  /// and std.
  struct Point {
    double mean_mg = 0.0, std_mg = 0.0;
    std::vector<double> dmean, dstd;
  };
  const Point& at(const std::vector<double>& v) {
    if (v == last_v_) return last_;
    std::vector<std::vector<double>> jac;
    const std::vector<double> x = request_.inputs_of(decision(v), &jac);
    const Prediction p = model_.predict(x, /*with_gradients=*/true);
    last_ = Point{p.mean_mg, p.std_mg, std::vector<double>(k_, 0.0), std::vector<double>(k_, 0.0)};
    for (std::size_t kk = 0; kk < k_; ++kk) {
      const double span = request_.bounds[kk].upper - request_.bounds[kk].lower;
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double dxi = i < jac.size() && kk < jac[i].size() ? jac[i][kk] : 0.0;
        last_.dmean[kk] += p.dmean_dx[i] * dxi * span;
        last_.dstd[kk] += p.dstd_dx[i] * dxi * span;
      }
    }
    last_v_ = v;
    return last_;
  }
  double residual(const std::vector<double>& v) { return at(v).mean_mg - request_.target_mg; }
  bool reaches(const std::vector<double>& v) {
    return std::abs(residual(v)) <= request_.constraint_tolerance_mg;
  }
  /// Newton steps along the mean's gradient onto mean = target, within the box.
  std::vector<double> project(std::vector<double> v) {
    for (int step = 0; step < 12 && !reaches(v); ++step) {
      const Point& p = at(v);
      double g2 = 0.0;
      for (double g : p.dmean) g2 += g * g;
      if (!(g2 > 1e-18)) break;
      const double r = p.mean_mg - request_.target_mg;
      std::vector<double> next = v;
      for (std::size_t i = 0; i < k_; ++i)
        next[i] = std::clamp(v[i] - r * p.dmean[i] / g2, 0.0, 1.0);
      if (next == v) break;
      v = std::move(next);
    }
    return v;
  }

 private:
  const GpModel& model_;
  const MappedInverseRequest& request_;
  std::size_t k_;
  std::vector<double> last_v_;
  Point last_;
};

double residual_constraint(unsigned n, const double* x, double* grad, void* data) {
  auto* problem = static_cast<MappedProblem*>(data);
  const std::vector<double> v(x, x + n);
  const double r = problem->residual(v);
  if (grad != nullptr) std::copy_n(problem->at(v).dmean.begin(), n, grad);
  return r;
}

// Evenly spaced points of the unit box, at most 64 in all.
std::vector<std::vector<double>> grid(std::size_t k, int per_dimension) {
  int n = std::max(2, per_dimension);
  while (k > 1 && std::pow(double(n), double(k)) > 64.0 && n > 2) --n;
  std::vector<std::vector<double>> pts;
  std::vector<int> index(k, 0);
  while (true) {
    std::vector<double> v(k);
    for (std::size_t i = 0; i < k; ++i) v[i] = double(index[i]) / double(n - 1);
    pts.push_back(std::move(v));
    std::size_t i = 0;
    while (i < k && ++index[i] == n) index[i++] = 0;
    if (i == k) break;
  }
  return pts;
}

}  // namespace

MappedInverseResult solve_inverse_mapped(const GpModel& model,
                                         const MappedInverseRequest& request) {
  if (request.bounds.empty()) throw UsageError("mapped inverse: no decision variable");
  if (!request.inputs_of) throw UsageError("mapped inverse: no input map");
  for (const InputBounds& b : request.bounds)
    if (!std::isfinite(b.lower) || !std::isfinite(b.upper) || !(b.lower < b.upper))
      throw UsageError("mapped inverse: a bound is empty or not finite");
  MappedProblem problem(model, request);
  const std::size_t k = problem.dim();

  // Scan, then project the points nearest the target onto mean = target.
  std::vector<std::vector<double>> scan = grid(k, request.scan_points);
  std::sort(scan.begin(), scan.end(), [&](const auto& a, const auto& b) {
    return std::abs(problem.residual(a)) < std::abs(problem.residual(b));
  });
  std::vector<std::vector<double>> starts;
  for (const auto& v : scan) {
    if (starts.size() >= static_cast<std::size_t>(std::max(1, request.starts))) break;
    const std::vector<double> p = problem.project(v);
    if (problem.reaches(p)) starts.push_back(p);
  }

  std::vector<double> best;
  double best_std = std::numeric_limits<double>::infinity();
  std::string method;
  auto consider = [&](const std::vector<double>& v_raw, const char* how) {
    const std::vector<double> v = problem.project(v_raw);
    if (!problem.reaches(v)) return;
    const double s = problem.at(v).std_mg;
    if (s < best_std) {
      best_std = s;
      best = v;
      method = how;
    }
  };
  for (const auto& s : starts) consider(s, "scan + newton");

  const std::vector<double> lo(k, 0.0), hi(k, 1.0);
  const Objective std_objective = [&](const std::vector<double>& v, std::vector<double>& g) {
    const auto& p = problem.at(v);
    if (!g.empty()) g = p.dstd;
    return p.std_mg;
  };
  const auto feasible = [&](const std::vector<double>& v) { return problem.reaches(v); };
  for (const auto& s : starts) {
    nlopt::opt auglag = make_auglag_lbfgs(lo, hi, &residual_constraint, &problem,
                                          1e-2 * request.constraint_tolerance_mg);
    consider(run_minimisation(auglag, std_objective, s, feasible).x, "auglag+lbfgs");
  }

  if (best.empty()) {
    // Not reachable in the box: the closest mean, from the best scan point.
    const Objective squared = [&](const std::vector<double>& v, std::vector<double>& g) {
      const auto& p = problem.at(v);
      const double r = p.mean_mg - request.target_mg;
      if (!g.empty())
        for (std::size_t i = 0; i < k; ++i) g[i] = 2.0 * r * p.dmean[i];
      return r * r;
    };
    nlopt::opt opt = make_lbfgs(lo, hi, 1e-10, 200);
    best = run_minimisation(opt, squared, scan.front()).x;
    if (std::abs(problem.residual(best)) > std::abs(problem.residual(scan.front())))
      best = scan.front();
    method = "closest reachable (lbfgs on the squared residual)";
  }
  MappedInverseResult out;
  out.decision = problem.decision(best);
  out.inputs = request.inputs_of(out.decision, nullptr);
  const auto& p = problem.at(best);
  out.mean_mg = p.mean_mg;
  out.std_mg = p.std_mg;
  out.reachable = problem.reaches(best);
  out.method = method;
  return out;
}

}  // namespace granular::gpr
