#pragma once
// Hyperparameters, the covariance, its Cholesky factor (with escalating jitter) and the
// exact log marginal likelihood of replicate groups with its analytic gradient.
//
// Likelihood of replicates: trials y_gj, j = 1..n_g, at one input x_g share f(x_g). Their
// joint density equals N(ybar | m, K + diag(sigma_g^2 / n_g)) over group means times, per
// group, (2 pi sigma_g^2)^(-(n_g-1)/2) n_g^(-1/2) exp(-S_g / (2 sigma_g^2)), S_g the
// within-group sum of squares. So the value here is the log marginal likelihood of all
// trials (identical to the uncollapsed GP's), at O(m^3) for m unique inputs.
#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string_view>

#include "granular/gpr/kernel.hpp"
#include "granular/gpr/mean_function.hpp"
#include "granular/gpr/training_data.hpp"

namespace granular::gpr {

enum class NoiseKind {
  kHomoscedastic,  ///< sigma^2 constant; "homoscedastic"
  kLogLinear,      ///< log sigma^2(x) = log noise_variance + slopes . x_scaled; "heteroscedastic"
};
std::string_view to_string(NoiseKind kind);
/// "homoscedastic" / "heteroscedastic"; throws granular::UsageError otherwise.
NoiseKind noise_from_string(std::string_view name);

/// Kernel, mean and noise model: the structure a fit chooses hyperparameters for.
struct ModelStructure {
  KernelKind kernel = KernelKind::kSquaredExponential;
  MeanFunction mean{};
  NoiseKind noise = NoiseKind::kHomoscedastic;
};

/// All in scaled units (see Scaling).
struct Hyperparameters {
  double signal_variance = 1.0;
  Eigen::VectorXd length_scales;    ///< one per input, > 0
  double noise_variance = 1e-2;     ///< sigma^2 at x_scaled = 0 (everywhere if homoscedastic)
  Eigen::VectorXd noise_slopes;     ///< kLogLinear: one per input; otherwise empty
  Eigen::VectorXd mean_parameters;  ///< MeanFunction::parameter_count() values

  /// Noise variance at scaled input x.
  double noise_variance_at(const Eigen::Ref<const Eigen::VectorXd>& x) const;
};

/// Thrown when the covariance is not positive definite even with the largest jitter.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Packing for the optimiser: [log sf2, log ell (d), log sn2, slopes (d if log-linear),
/// mean parameters].
std::size_t packed_size(const ModelStructure& s, std::size_t input_count);
Eigen::VectorXd pack(const ModelStructure& s, const Hyperparameters& h);
Hyperparameters unpack(const ModelStructure& s, std::size_t input_count,
                       const Eigen::VectorXd& theta);

/// The factorised covariance of the group means.
struct Factorisation {
  Eigen::MatrixXd lower;        ///< L with L L^T = K + diag(noise_diag) + jitter I (lower part)
  Eigen::VectorXd noise_diag;   ///< sigma_g^2 / n_g
  Eigen::VectorXd group_noise;  ///< sigma_g^2
  Eigen::VectorXd residual;     ///< ybar - m(x_g)
  Eigen::VectorXd alpha;        ///< (K + D)^-1 residual
  double jitter = 0.0;          ///< added to the diagonal (0 unless ill-conditioned)
};

/// Covariance between scaled points a and b (no noise).
double covariance(const ModelStructure& s, const Hyperparameters& h,
                  const Eigen::Ref<const Eigen::RowVectorXd>& a,
                  const Eigen::Ref<const Eigen::RowVectorXd>& b);

/// Builds and factorises the covariance; on failure adds jitter 1e-10, 1e-9, ... 1e-4
/// times the mean diagonal. Throws NumericalError if even that fails. O(m^3).
Factorisation factorise(const ModelStructure& s, const Hyperparameters& h,
                        const ReplicateGroups& groups);

/// Log marginal likelihood of all trials from a factorisation. O(m^2).
double log_marginal_likelihood(const Factorisation& f, const ReplicateGroups& groups);

/// Buffers reused across likelihood evaluations (the optimiser's objective), so that an
/// evaluation allocates nothing once the sizes are known. One m x m matrix (factor.lower):
/// its lower part holds the Cholesky factor and then (K + D)^-1, its strict upper part the
/// kernel values; the rest is O(m d).
struct LikelihoodWorkspace {
  Factorisation factor;
  Eigen::VectorXd xrow, dnoise, inv_ell2;
  Eigen::ArrayXXd e2;                 ///< per column: squared scaled differences
  Eigen::ArrayXd r2, profile, sr, w;  ///< per column scratch
};

/// Log marginal likelihood at packed theta and, if grad is non-null, its gradient with
/// respect to theta. The gradient uses (K + D)^-1 from the Cholesky factor (LAPACK dpotri,
/// or Eigen where LAPACK is absent): 0.5 tr((alpha alpha^T - (K + D)^-1) dK/dtheta) summed
/// over the lower triangle without forming products. About m^3 flops + O(m^2 d).
/// Throws NumericalError like factorise().
double log_marginal_likelihood(const ModelStructure& s, const ReplicateGroups& groups,
                               const Eigen::VectorXd& theta, Eigen::VectorXd* grad);
/// The same, reusing `workspace` (pass the same one for every evaluation on these groups).
double log_marginal_likelihood(const ModelStructure& s, const ReplicateGroups& groups,
                               const Eigen::VectorXd& theta, Eigen::VectorXd* grad,
                               LikelihoodWorkspace& workspace);

}  // namespace granular::gpr
