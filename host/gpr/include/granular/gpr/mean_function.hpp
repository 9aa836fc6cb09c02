#pragma once
// Prior mean functions of the GP, on scaled inputs and scaled outputs.
//
// The paper's physics-informed mean (eq. 7) is the sigmoid
//   m(x) = K / (1 + exp(-B (x_i - x0)))
// on one chosen input x_i; K, B and x0 are hyperparameters fitted with the kernel's. Its
// lower asymptote is 0, which is why models with a sigmoid mean scale the output without
// centring it (0 mg stays 0).
#include <cstddef>
#include <span>
#include <string_view>

namespace granular::gpr {

enum class MeanKind {
  kZero,      ///< m = 0 on centred, scaled outputs (scikit-learn's normalize_y); CLI "zero"
  kConstant,  ///< m = c, c fitted; CLI "constant"
  kSigmoid,   ///< m = K / (1 + exp(-B (x_i - x0))); CLI "sigmoid"
};

std::string_view to_string(MeanKind kind);
/// Parses "zero" / "constant" / "sigmoid"; throws granular::UsageError otherwise.
MeanKind mean_from_string(std::string_view name);

/// A mean function: its kind and, for the sigmoid, the input it acts on.
struct MeanFunction {
  MeanKind kind = MeanKind::kZero;
  std::size_t input_index = 0;  ///< sigmoid only: index of x_i among the model inputs

  /// 0, 1 or 3 (K, B, x0).
  std::size_t parameter_count() const;
  /// m(x). x: scaled inputs; params: parameter_count() values.
  double value(std::span<const double> x, std::span<const double> params) const;
  /// dm/dparams into out (parameter_count() values).
  void parameter_gradient(std::span<const double> x, std::span<const double> params,
                          std::span<double> out) const;
  /// dm/dx_j (scaled).
  double input_derivative(std::span<const double> x, std::span<const double> params,
                          std::size_t j) const;
};

}  // namespace granular::gpr
