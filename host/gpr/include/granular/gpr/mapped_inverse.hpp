#pragma once
// The inverse problem over decision variables that the model's inputs are functions of:
// minimise the predicted standard deviation at x(u) subject to predicted mean = target,
// u within bounds. solve_inverse() (inverse_solver.hpp) chooses model inputs directly; here
// some inputs move with the decision (the seen scoop model's mass-map inputs move with the
// pile score the strokes build), so the solver works on u and follows x(u) with its
// Jacobian (chain rule on the model's input gradients).
//
// Method: a scan of the box (evenly spaced points, `scan_points` per dimension at most 64 in
// all) locates the reachable region; the scan points nearest the target are projected onto
// mean = target by Newton steps along the mean's gradient; from the `starts` best of them
// NLopt's augmented Lagrangian around LD_LBFGS (the paper's L-BFGS-B, bounds in the box)
// minimises the std. Answers are checked here: only |mean - target| <=
// constraint_tolerance_mg counts as reachable. When no point reaches the target, the
// closest reachable mean is returned (LD_LBFGS on (mean - target)^2).
#include <functional>
#include <string>
#include <vector>

#include "granular/gpr/gp_model.hpp"
#include "granular/gpr/inverse_solver.hpp"

namespace granular::gpr {

/// x(u): the model's inputs (spec order) at decision u; when `jacobian` is not null it is
/// filled with d x_i / d u_k as jacobian[i][k].
using InputMap = std::function<std::vector<double>(const std::vector<double>& u,
                                                   std::vector<std::vector<double>>* jacobian)>;

struct MappedInverseRequest {
  double target_mg = 0.0;
  std::vector<InputBounds> bounds;  ///< one per decision variable (lower < upper, finite)
  InputMap inputs_of;
  int starts = 3;  ///< local optimisations (from the best projected scan points)
  int scan_points = 16;
  double constraint_tolerance_mg = 0.01;
};

struct MappedInverseResult {
  std::vector<double> decision;        ///< u
  std::vector<double> inputs;          ///< x(u)
  double mean_mg = 0.0, std_mg = 0.0;  ///< the prediction at x(u)
  bool reachable = false;              ///< |mean - target| <= constraint_tolerance_mg
  std::string method;                  ///< which step produced the answer
};

/// Solves it. Throws granular::UsageError if a bound is empty or not finite, there is no
/// decision variable, or inputs_of is missing.
MappedInverseResult solve_inverse_mapped(const GpModel& model, const MappedInverseRequest& request);

}  // namespace granular::gpr
