#pragma once
// Stationary covariance kernels on scaled inputs.
//
// Every kernel here is k(x, x') = signal_variance * profile(r2) with
// r2 = sum_j ((x_j - x'_j) / length_scale_j)^2 (one length scale per input, "ARD").
// The profile has value 1 at r2 = 0. Both are the same functions scikit-learn calls
// RBF and Matern(nu = 2.5).
#include <string_view>

namespace granular::gpr {

enum class KernelKind {
  kSquaredExponential,  ///< exp(-r2 / 2); CLI name "se"
  kMatern52,            ///< (1 + sqrt5 r + 5 r^2 / 3) exp(-sqrt5 r); CLI name "matern52"
};

/// "se" or "matern52".
std::string_view to_string(KernelKind kind);

/// Parses "se" / "matern52". Throws granular::UsageError naming the bad value.
KernelKind kernel_from_string(std::string_view name);

/// The unit-variance profile at squared scaled distance r2 >= 0.
double kernel_profile(KernelKind kind, double r2);

/// d profile / d r2 at r2 >= 0 (finite at r2 = 0 for both kernels).
double kernel_profile_dr2(KernelKind kind, double r2);

/// The same derivative from an already computed profile value (no exponential).
double kernel_profile_dr2_from_value(KernelKind kind, double r2, double profile);

}  // namespace granular::gpr
