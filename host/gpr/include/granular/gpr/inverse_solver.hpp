#pragma once
// The inverse problem (paper section 3, eqs. 4-6): given a desired outcome and the fixed,
// uncontrollable inputs (container_mg when scooping, inscoop_mg when pouring), choose the
// controllable inputs within bounds that minimise the predicted standard deviation subject
// to predicted mean = desired.
//
// Method: a scan of the box finds where the mean can reach the target (and the closest
// reachable outcome when it cannot: minimise (mean - target)^2 with LD_LBFGS); scan points
// are projected onto mean = target by Newton steps; from the best of them NLopt's
// augmented Lagrangian around LD_LBFGS (the paper's L-BFGS-B) minimises the std, LD_SLSQP
// does the same as a cross-check, and every answer is re-checked here: only points with
// |mean - target| <= constraint_tolerance_mg count as reachable answers.
#include <map>
#include <string>
#include <vector>

#include "granular/gpr/gp_model.hpp"

namespace granular::gpr {

struct InputBounds {
  double lower = 0.0, upper = 0.0;
};

enum class InverseObjective {
  kMinimiseStd,                         ///< the paper: min std s.t. mean = target
  kMaximiseProbabilityWithinTolerance,  ///< max P(|outcome - target| <= tolerance_mg)
};

struct InverseRequest {
  double target_mg = 0.0;
  /// Value of every uncontrollable input by name (and optionally controllable ones to pin).
  std::map<std::string, double> fixed;
  /// Bounds of controllable inputs by name; missing ones: default_bounds().
  std::map<std::string, InputBounds> bounds;
  InverseObjective objective = InverseObjective::kMinimiseStd;
  double tolerance_mg = 1.0;              ///< half-width for the probability objective
  double constraint_tolerance_mg = 0.01;  ///< |mean - target| that counts as reached
  int starts = 4;                         ///< local optimisations per optimiser
  bool cross_check_slsqp = true;
};

struct InverseResult {
  std::vector<double> inputs;          ///< all inputs in spec order (fixed ones as given)
  double mean_mg = 0.0, std_mg = 0.0;  ///< prediction at `inputs` (physical, see gp_model.hpp)
  double residual_mg = 0.0;            ///< mean_mg - target_mg
  bool reachable = false;              ///< some input in the bounds meets mean = target
  double closest_reachable_mg = 0.0;   ///< reachable: = mean_mg; else the nearest reachable mean
  double probability_within_tolerance = 0.0;  ///< P(|outcome - target| <= tolerance_mg)
  std::string method;                         ///< which step produced the answer
  int evaluations = 0;                        ///< model predictions used
};

/// Default bounds of the controllable inputs: angle_deg 30-80 deg (paper eq. 6), every
/// other input the range of the training trials.
std::map<std::string, InputBounds> default_bounds(const GpModel& model);

/// Solves the inverse problem. Throws granular::UsageError naming the input when an
/// uncontrollable input is not fixed, a name is unknown, a bound is given for a fixed
/// input, or a bound is empty or not finite.
InverseResult solve_inverse(const GpModel& model, const InverseRequest& request);

}  // namespace granular::gpr
