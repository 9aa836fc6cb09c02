#pragma once
// Hyperparameter fit: maximise the exact log marginal likelihood (likelihood.hpp) with
// NLopt LD_LBFGS, analytic gradients, bounds and several restarts from spread points.
#include <cstddef>
#include <optional>
#include <string>

#include "granular/gpr/likelihood.hpp"

namespace granular::gpr {

/// Bounds in scaled units (inputs and output standardised, see Scaling).
struct HyperparameterBounds {
  double min_length_scale = 1e-3, max_length_scale = 1e3;
  double min_signal_variance = 1e-4, max_signal_variance = 1e4;
  double min_noise_variance = 1e-8, max_noise_variance = 1e2;
  double max_abs_noise_slope = 3.0;  ///< heteroscedastic: |d log sigma^2 / d x_scaled|
};

/// Which noise model a fit uses. kAuto fits the homoscedastic model and, when at least
/// max(3, d + 2) inputs are replicated, also the heteroscedastic one, and keeps it only if
/// the likelihood-ratio test prefers it at the 1 % level (2 dLML > chi2_0.99(d)).
enum class NoiseChoice { kAuto, kHomoscedastic, kHeteroscedastic };

/// A Gaussian prior on the packed parameters (likelihood.hpp's pack() order, homoscedastic
/// structure): the fit maximises LML + log N(theta | mean, diag(sd^2)) (transfer.hpp).
struct ParameterPrior {
  Eigen::VectorXd mean, sd;
};

struct FitOptions {
  int starts = 6;  ///< optimisations from spread points (>= 1)
  int max_evaluations_per_start = 300;
  /// Stopping tolerances of each start (NLopt): relative change of the packed parameters
  /// and of the LML between iterations. 1e-6 in the LML is 1e-4 at LML 100 and 2e-3 at
  /// LML 2000, far below what changes a prediction; tests check the result against
  /// scikit-learn's optimum (ours >= theirs - 1e-3).
  double xtol_rel = 1e-7;
  double ftol_rel = 1e-6;
  /// A start that comes within this distance (max-norm, packed parameters, i.e. ~1 % in
  /// every scale) of the optimum an earlier start converged to stops there: it would only
  /// find that optimum again. 0 runs every start to its own convergence.
  double join_distance = 1e-2;
  unsigned vector_storage = 10;  ///< L-BFGS memory (NLopt's default is huge)
  NoiseChoice noise = NoiseChoice::kAuto;
  HyperparameterBounds bounds{};
  /// Used as the first starting point when set (e.g. the previous fit when refitting).
  std::optional<Hyperparameters> initial{};
  /// When set: maximum a posteriori under this prior, homoscedastic noise only (the prior
  /// has no noise slopes). Sizes must equal packed_size() of the homoscedastic structure.
  std::optional<ParameterPrior> prior{};
};

struct FitReport {
  double log_marginal_likelihood = 0.0;  ///< of all trials, at the chosen hyperparameters
  std::string termination;               ///< NLopt's reason for the best start, as text
  int evaluations = 0;                   ///< likelihood evaluations over all starts
  int starts = 0;
  NoiseKind noise = NoiseKind::kHomoscedastic;
  double heteroscedastic_lml_gain = 0.0;  ///< LML(hetero) - LML(homo) when both were fitted
};

struct FitResult {
  Hyperparameters hyperparameters;
  ModelStructure structure;  ///< as given, with the chosen noise kind
  FitReport report;
};

/// Fits hyperparameters of `structure` (its noise kind is replaced per options.noise) to
/// the groups. Preconditions: groups not empty, options.starts >= 1. Throws NumericalError
/// only if no start produced a finite likelihood.
FitResult fit_hyperparameters(const ModelStructure& structure, const ReplicateGroups& groups,
                              const FitOptions& options);

}  // namespace granular::gpr
