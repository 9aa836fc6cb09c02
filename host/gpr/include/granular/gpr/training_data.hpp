#pragma once
// Trials, the two model kinds (scoop, pour), input/output scaling and the collapse of
// repeated trials at the same inputs into replicate groups.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace granular::gpr {

/// One experiment: the inputs in the order of ModelSpec::input_names (physical units) and
/// the measured outcome in mg.
struct Trial {
  std::vector<double> inputs;
  double outcome_mg = 0.0;
};

/// What a model predicts from what. Two kinds exist:
///   scoop: inputs score, container_mg (fixed: container_mg) -> scooped_mg
///   pour:  inputs angle_deg, accel, inscoop_mg (fixed: inscoop_mg) -> poured_mg
struct ModelSpec {
  std::string kind;                      ///< "scoop" or "pour"
  std::vector<std::string> input_names;  ///< CSV column names, in model order
  std::vector<bool> controllable;        ///< per input: chosen by the inverse solver?
  std::string output_name;               ///< CSV column of the outcome
  std::size_t default_mean_input = 0;    ///< the sigmoid mean's default input
  std::size_t input_count() const { return input_names.size(); }
  /// Index of an input by name; throws granular::UsageError naming it if unknown.
  std::size_t input_index(std::string_view name) const;
};

/// The spec of "scoop" or "pour"; throws granular::UsageError for another kind.
ModelSpec spec_for_kind(std::string_view kind);

/// Affine scaling of inputs and output: x_s = (x - x_offset) / x_scale,
/// y_s = (y - y_offset) / y_scale. Fixed when a model is fitted; online additions keep it.
struct Scaling {
  Eigen::VectorXd x_offset, x_scale;
  double y_offset = 0.0, y_scale = 1.0;

  /// Inputs: mean and population standard deviation (1 where an input is constant).
  /// Output: scale = population standard deviation (1 if constant); offset = the mean when
  /// centre_output, else 0. Precondition: trials not empty, all of equal input count.
  static Scaling from_trials(const std::vector<Trial>& trials, bool centre_output);
  Eigen::VectorXd scale_inputs(const std::vector<double>& x) const;
};

/// Trials collapsed to unique (scaled) inputs. Exact replicates (bit-identical inputs) are
/// one group with count, mean and within-group sum of squared deviations, which is all the
/// exact likelihood of the replicates needs.
struct ReplicateGroups {
  Eigen::MatrixXd x;       ///< m x d scaled inputs, one row per unique input
  Eigen::VectorXd count;   ///< m trials per group (>= 1)
  Eigen::VectorXd mean;    ///< m scaled mean outcome
  Eigen::VectorXd sum_sq;  ///< m within-group sum of squared deviations (scaled units)
  std::vector<std::vector<double>> raw_inputs;  ///< m physical inputs (for exact matching)

  std::size_t size() const { return static_cast<std::size_t>(x.rows()); }
  /// Adds one trial (Welford update of its group or a new group). Returns the group index
  /// and whether it is new.
  std::pair<std::size_t, bool> add(const Trial& trial, const Scaling& scaling);
  static ReplicateGroups from_trials(const std::vector<Trial>& trials, const Scaling& scaling);
  /// Number of groups with at least two trials.
  std::size_t replicated_group_count() const;
};

}  // namespace granular::gpr
