#pragma once
// The one place NLopt is called from: runs an optimiser, keeps the best point it evaluated
// and turns every way NLopt 2.7.1 can end (result codes and exceptions, including the bare
// "nlopt failure" its LBFGS line search throws next to an optimum) into a result value.
#include <functional>
#include <string>
#include <vector>

#include <nlopt.hpp>

namespace granular::gpr {

/// f(x, grad) -> value; grad is empty when the algorithm does not want it.
using Objective = std::function<double(const std::vector<double>& x, std::vector<double>& grad)>;

struct OptimiseOutcome {
  std::vector<double> x;    ///< the best point evaluated (minimisation: lowest value)
  double value = 0.0;       ///< the objective there
  int nlopt_code = 0;       ///< NLopt's result code (negative: failure), see below
  std::string termination;  ///< readable: "converged (xtol_rel)", "line search gave up ..."
  int evaluations = 0;
  bool ok() const { return nlopt_code > 0 || nlopt_code == -4; }  // success or roundoff
};

/// Readable text of an NLopt result code.
std::string nlopt_result_text(int code);

/// Minimises `objective` with `opt` (already configured: bounds, tolerances, constraints)
/// from x0. Never throws for NLopt's own failures: they become nlopt_code/termination and
/// the best point seen is returned. Exceptions thrown by `objective` itself (other than
/// std::bad_alloc) are treated the same way. Precondition: x0.size() == opt.get_dimension().
/// For a maximisation pass a negated objective. When `feasible` is given, only points it
/// accepts count as "best" (if none does, the last evaluated point is returned).
OptimiseOutcome run_minimisation(
    nlopt::opt& opt, const Objective& objective, std::vector<double> x0,
    const std::function<bool(const std::vector<double>&)>& feasible = {});

/// A configured LD_LBFGS with small vector storage (NLopt's default allocates tens of MB
/// per optimisation), the given bounds and relative tolerances.
nlopt::opt make_lbfgs(const std::vector<double>& lower, const std::vector<double>& upper,
                      double xtol_rel, int max_evaluations, unsigned vector_storage = 10,
                      double ftol_rel = 1e-12);

/// The inverse problems' constrained solver: AUGLAG over the box with make_lbfgs as its
/// local optimiser, and the one equality constraint `constraint(data)` = 0 to within
/// `constraint_tolerance` (both inverse solvers: minimum predicted sd at mean = target).
nlopt::opt make_auglag_lbfgs(const std::vector<double>& lower, const std::vector<double>& upper,
                             nlopt::func constraint, void* data, double constraint_tolerance);

}  // namespace granular::gpr
