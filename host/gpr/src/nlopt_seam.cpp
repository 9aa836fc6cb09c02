#include "granular/gpr/nlopt_seam.hpp"

#include <cmath>
#include <limits>
#include <new>
#include <stdexcept>

namespace granular::gpr {

std::string nlopt_result_text(int code) {
  switch (code) {
    case 1:
      return "converged";
    case 2:
      return "converged (stopval reached)";
    case 3:
      return "converged (ftol reached)";
    case 4:
      return "converged (xtol reached)";
    case 5:
      return "stopped: evaluation budget used (maxeval)";
    case 6:
      return "stopped: time budget used (maxtime)";
    case -1:
      return "failure (NLopt 'nlopt failure': line search gave up; best point kept)";
    case -2:
      return "failure: invalid arguments";
    case -3:
      return "failure: out of memory";
    case -4:
      return "stopped: roundoff limited (best point kept)";
    case -5:
      return "stopped: forced stop";
    default:
      return "unknown NLopt result " + std::to_string(code);
  }
}

namespace {
struct Tracker {
  const Objective* objective;
  const std::function<bool(const std::vector<double>&)>* feasible;
  std::vector<double> best_x, last_x, scratch_grad;
  double best_value = std::numeric_limits<double>::infinity();
  int evaluations = 0;
  bool have_best = false;
};

double trampoline(unsigned n, const double* x, double* grad, void* data) {
  auto* t = static_cast<Tracker*>(data);
  std::vector<double> xv(x, x + n);
  t->scratch_grad.assign(grad != nullptr ? n : 0U, 0.0);
  const double v = (*t->objective)(xv, t->scratch_grad);
  if (grad != nullptr) {
    for (unsigned i = 0; i < n; ++i) grad[i] = t->scratch_grad[i];
  }
  ++t->evaluations;
  t->last_x = xv;
  const bool ok = !*t->feasible || (*t->feasible)(xv);
  if (ok && std::isfinite(v) && v < t->best_value) {
    t->best_value = v;
    t->best_x = std::move(xv);
    t->have_best = true;
  }
  return v;
}
}  // namespace

OptimiseOutcome run_minimisation(nlopt::opt& opt, const Objective& objective,
                                 std::vector<double> x0,
                                 const std::function<bool(const std::vector<double>&)>& feasible) {
  Tracker tracker{&objective, &feasible, {}, {}, {}};
  opt.set_min_objective(&trampoline, &tracker);
  OptimiseOutcome out;
  double value = 0.0;
  try {
    out.nlopt_code = static_cast<int>(opt.optimize(x0, value));
  } catch (const nlopt::roundoff_limited&) {
    out.nlopt_code = -4;
  } catch (const nlopt::forced_stop&) {
    out.nlopt_code = -5;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::invalid_argument&) {
    out.nlopt_code = -2;
  } catch (const std::runtime_error&) {
    out.nlopt_code = -1;  // NLopt 2.7.1: bare "nlopt failure"
  }
  out.termination = nlopt_result_text(out.nlopt_code);
  out.evaluations = tracker.evaluations;
  if (tracker.have_best) {
    out.x = tracker.best_x;
    out.value = tracker.best_value;
  } else if (!tracker.last_x.empty()) {
    out.x = tracker.last_x;
    std::vector<double> g;
    out.value = objective(out.x, g);
  } else {
    out.x = x0;
    std::vector<double> g;
    out.value = objective(out.x, g);
  }
  return out;
}

nlopt::opt make_lbfgs(const std::vector<double>& lower, const std::vector<double>& upper,
                      double xtol_rel, int max_evaluations, unsigned vector_storage,
                      double ftol_rel) {
  nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(lower.size()));
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_xtol_rel(xtol_rel);
  opt.set_ftol_rel(ftol_rel);
  opt.set_maxeval(max_evaluations);
  opt.set_vector_storage(vector_storage);
  return opt;
}

nlopt::opt make_auglag_lbfgs(const std::vector<double>& lower, const std::vector<double>& upper,
                             nlopt::func constraint, void* data, double constraint_tolerance) {
  nlopt::opt local = make_lbfgs(lower, upper, 1e-8, 100);
  nlopt::opt auglag(nlopt::AUGLAG, static_cast<unsigned>(lower.size()));
  auglag.set_lower_bounds(lower);
  auglag.set_upper_bounds(upper);
  auglag.set_local_optimizer(local);
  auglag.set_xtol_rel(1e-8);
  auglag.set_maxeval(300);
  auglag.add_equality_constraint(constraint, data, constraint_tolerance);
  return auglag;
}

}  // namespace granular::gpr
