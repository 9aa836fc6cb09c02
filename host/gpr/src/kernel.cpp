#include "granular/gpr/kernel.hpp"

#include <cmath>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::gpr {

std::string_view to_string(KernelKind kind) {
  return kind == KernelKind::kSquaredExponential ? "se" : "matern52";
}

KernelKind kernel_from_string(std::string_view name) {
  if (name == "se") return KernelKind::kSquaredExponential;
  if (name == "matern52") return KernelKind::kMatern52;
  throw UsageError("unknown kernel '" + std::string(name) + "' (expected se or matern52)");
}

double kernel_profile(KernelKind kind, double r2) {
  if (kind == KernelKind::kSquaredExponential) return std::exp(-0.5 * r2);
  const double sr = std::sqrt(5.0 * r2);
  return (1.0 + sr + 5.0 * r2 / 3.0) * std::exp(-sr);
}

double kernel_profile_dr2(KernelKind kind, double r2) {
  if (kind == KernelKind::kSquaredExponential) return -0.5 * std::exp(-0.5 * r2);
  const double sr = std::sqrt(5.0 * r2);
  return -(5.0 / 6.0) * (1.0 + sr) * std::exp(-sr);
}

double kernel_profile_dr2_from_value(KernelKind kind, double r2, double profile) {
  if (kind == KernelKind::kSquaredExponential) return -0.5 * profile;
  const double sr = std::sqrt(5.0 * r2);
  return -(5.0 / 6.0) * (1.0 + sr) * profile / (1.0 + sr + 5.0 * r2 / 3.0);
}

}  // namespace granular::gpr
