#pragma once
// Transfer from other materials: a prior on the hyperparameters (kernel, noise and the
// sigmoid mean) learned from models of other materials fitted to many trials, for a model of
// a new material fitted to few.
//
// Hyperparameters of a fit live in that fit's scaled units (Scaling), which differ between
// materials and data sets. A prior is kept in a portable form instead: length scales, the
// sigmoid's slope B and midpoint x0 in physical units of the controls (score, angle, accel:
// the same for every material), in the input's own scale for the masses (container and
// scoop contents, whose ranges scale with the density), and the output-side parameters
// (signal and noise variance, the sigmoid's height K, a constant mean) relative to the
// output's own scale, since the masses differ between materials (density) but the shape of
// the response and its signal-to-noise ratio transfer. The centre is the mean over the sources (log
// domain for the positive parameters), the spread sqrt(floor^2 + variance across the sources). The
// new material's fit maximises log marginal likelihood + log prior (a Gaussian on the packed
// log-parameters) from the prior's centre, so few trials move it only as far as they have evidence
// for, and many trials dominate it.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "granular/gpr/fit.hpp"
#include "granular/gpr/training_data.hpp"

namespace granular::gpr {

class GpModel;

/// One model the prior was learned from: its name (the material) and trial count.
struct TransferSource {
  std::string name;
  std::size_t trials = 0;
};

struct TransferPrior {
  std::vector<TransferSource> sources;
  /// The sources' kernel and mean function (the new model uses the same); homoscedastic.
  ModelStructure structure;
  std::size_t input_count = 0;
  /// Per input: kept in the input's own scale (a mass) rather than in physical units.
  std::vector<bool> in_own_scale;
  /// Portable parameters in pack() order: [log sf2_rel, log ell_phys (d), log sn2_rel,
  /// mean parameters (sigmoid: K_rel, B per physical unit, x0 physical)].
  Eigen::VectorXd centre, spread;

  /// The prior in the packed (scaled) parameters of a fit with `scaling`.
  ParameterPrior packed_for(const Scaling& scaling) const;
  /// The prior's centre as hyperparameters for `scaling` (the fit's first start).
  Hyperparameters initial_for(const Scaling& scaling) const;
  /// "coarse_salt (100 trials), silica_sand (100 trials)".
  std::string describe() const;
};

/// How wide the prior is at least, whatever the sources agree on: in the log of the
/// positive parameters, and relative to the parameter's typical size for the others.
struct TransferFloors {
  double log_parameter = 0.3;  ///< log sf2, log ell, log sn2 (a factor of e^0.3 = 1.35)
  double mean_height = 0.2;    ///< sigmoid K or constant mean, in output scales
  double mean_slope = 0.25;    ///< sigmoid B, relative to |B|
  double mean_midpoint = 0.2;  ///< sigmoid x0, in the input's scales
};

/// The inputs a prior keeps in their own scale: the masses (names ending in `_mg`:
/// container_mg, inscoop_mg), whose ranges differ between materials with the density as the
/// outcomes' do; the controls (score, angle_deg, accel) are the same for every material.
std::vector<bool> inputs_in_own_scale(const ModelSpec& spec);

/// Learns a prior from fitted models of other materials. Throws granular::UsageError when
/// `models` is empty or the models differ in kind, kernel or mean function.
TransferPrior learn_transfer_prior(const std::vector<const GpModel*>& models,
                                   const std::vector<TransferSource>& sources,
                                   const TransferFloors& floors = {});

}  // namespace granular::gpr
