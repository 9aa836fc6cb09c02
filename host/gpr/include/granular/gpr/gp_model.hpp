#pragma once
// A fitted GP model of a scooping or pouring outcome: prediction with gradients, online
// addition of trials and refitting.
//
// Non-negative outcomes. The GP models the outcome y = f(x) + noise as Gaussian (so the
// replicate likelihood, the O(n^2) online update and the comparison with scikit-learn stay
// exact), and the physical outcome is max(0, y): a rectified (censored) Gaussian. A mass
// is never negative, and "nothing poured" is a real outcome with positive probability (the
// paper: below the onset angle nothing pours), which a rectified Gaussian represents and a
// log warp cannot. Prediction::mean_mg / std_mg are that distribution's moments, so they
// are of the physical quantity; where the Gaussian lies well above 0 they equal its mean
// and standard deviation.
#include <cstddef>
#include <span>
#include <vector>

#include "granular/gpr/fit.hpp"
#include "granular/gpr/likelihood.hpp"
#include "granular/gpr/training_data.hpp"
#include "granular/gpr/transfer.hpp"

namespace granular::gpr {

/// What the user chooses before a fit (the CLI's --kernel, --mean).
struct ModelChoices {
  KernelKind kernel = KernelKind::kSquaredExponential;
  MeanKind mean = MeanKind::kSigmoid;
  std::optional<std::size_t> mean_input{};  ///< sigmoid input; default: spec's default
  /// Transfer from other materials (transfer.hpp): when set, the prior's kernel and mean
  /// function replace `kernel`, `mean` and `mean_input`, the fit is maximum a posteriori
  /// under the prior (homoscedastic), starting from its centre, and the model keeps the
  /// prior (refits use it too; model files record it).
  std::optional<TransferPrior> transfer{};
};

/// Prediction at one point. All in physical units (mg; gradients per unit of each input).
struct Prediction {
  double mean_mg = 0.0;           ///< E[max(0, y)]
  double std_mg = 0.0;            ///< SD[max(0, y)] (includes the trial noise)
  double gaussian_mean_mg = 0.0;  ///< mean of y = f + noise (= latent mean)
  double gaussian_std_mg = 0.0;   ///< SD of y = sqrt(latent_std^2 + noise_std^2)
  double latent_std_mg = 0.0;     ///< posterior SD of f alone (scikit-learn's std with alpha)
  double noise_std_mg = 0.0;      ///< trial noise SD at this input
  /// Filled when gradients are requested, one entry per input:
  std::vector<double> dmean_dx, dstd_dx;                    ///< of mean_mg, std_mg
  std::vector<double> dgaussian_mean_dx, dgaussian_std_dx;  ///< of the Gaussian's
};

struct RectifiedMoments;

class GpModel {
 public:
  /// Fits a model to trials: scaling from the data, replicates collapsed, hyperparameters
  /// by maximum likelihood. Throws granular::UsageError if trials is empty, has fewer than
  /// 2 trials, a trial with the wrong input count or a non-finite value.
  static GpModel fit(const ModelSpec& spec, std::vector<Trial> trials, const ModelChoices& choices,
                     const FitOptions& options = {});

  /// Builds a model from given parts without fitting (model files, tests, fixed
  /// hyperparameters). Factorises the covariance: O(m^3). Throws granular::UsageError on
  /// inconsistent sizes, NumericalError if the covariance cannot be factorised.
  static GpModel from_parts(ModelSpec spec, ModelStructure structure, Scaling scaling,
                            Hyperparameters hyperparameters, std::vector<Trial> trials,
                            FitReport report = {},
                            std::optional<TransferPrior> transfer = std::nullopt);

  /// Mean and SD at physical inputs (spec order). O(m d + m^2/2), gradients O(m^2) more.
  /// Precondition: inputs.size() == spec().input_count().
  Prediction predict(std::span<const double> inputs, bool with_gradients = false) const;
  /// predict() without gradients for each row, batched through matrix products: for up to
  /// 128 points at a time one kernel matrix K* (a vectorised exp), the means as K*^T alpha,
  /// one triangular solve for all points and the variances from the solution's column
  /// norms. Equal to predict() to rounding (tested to 1e-9). An empty batch gives an empty
  /// result. Throws granular::UsageError if a row has the wrong input count.
  std::vector<Prediction> predict_batch(const std::vector<std::vector<double>>& inputs) const;
  /// The same with the points as the columns of a (input_count() x count) matrix of
  /// physical inputs, without the copy of the nested vectors.
  std::vector<Prediction> predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& points) const;

  /// Adds a trial without refitting: extends the Cholesky factor by one row (new input) or
  /// updates it by one rank-1 downdate (a replicate of a known input). O(m^2). Scaling and
  /// hyperparameters are kept. When a refit schedule is set and due, refits afterwards.
  /// Throws granular::UsageError on a wrong input count or non-finite values.
  void add_trial(const Trial& trial);

  /// Refits scaling and hyperparameters on all trials, starting from the current ones.
  const FitReport& refit(const FitOptions& options = {});
  /// Refit automatically after every `trials` additions (0: only on demand).
  void set_refit_schedule(std::size_t trials, FitOptions options = {});

  /// Log marginal likelihood of all trials under the current hyperparameters. O(m).
  double log_marginal_likelihood() const;

  const ModelSpec& spec() const { return spec_; }
  const ModelStructure& structure() const { return structure_; }
  const Scaling& scaling() const { return scaling_; }
  const Hyperparameters& hyperparameters() const { return hyper_; }
  const std::vector<Trial>& trials() const { return trials_; }
  const ReplicateGroups& groups() const { return groups_; }
  const FitReport& fit_report() const { return report_; }
  /// The prior this model was transferred with; nullopt for a plain model.
  const std::optional<TransferPrior>& transfer() const { return transfer_; }
  double jitter() const { return factor_.jitter; }
  /// Smallest and largest value of input j among the trials.
  std::pair<double, double> input_range(std::size_t j) const;

 private:
  GpModel() = default;
  void refactorise();
  void update_alpha();
  // Physical-unit prediction from the scaled latent mean/variance and noise variance; the
  // rectified moments (with their derivatives) into r.
  Prediction physical_prediction(double mu_s, double var_s, double noise_s,
                                 RectifiedMoments& r) const;

  ModelSpec spec_;
  ModelStructure structure_;
  Scaling scaling_;
  Hyperparameters hyper_;
  std::vector<Trial> trials_;
  ReplicateGroups groups_;
  Factorisation factor_;
  FitReport report_;
  std::optional<TransferPrior> transfer_;
  std::size_t refit_every_ = 0, added_since_fit_ = 0;
  FitOptions refit_options_{};
};

/// Moments of max(0, Y) for Y ~ N(mu, s^2) and their partial derivatives.
struct RectifiedMoments {
  double mean, std, dmean_dmu, dmean_ds, dstd_dmu, dstd_ds;
};
RectifiedMoments rectified_moments(double mu, double s);

}  // namespace granular::gpr
