#include "granular/gpr/mean_function.hpp"

#include <cmath>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::gpr {

std::string_view to_string(MeanKind kind) {
  switch (kind) {
    case MeanKind::kZero:
      return "zero";
    case MeanKind::kConstant:
      return "constant";
    case MeanKind::kSigmoid:
      return "sigmoid";
  }
  return "zero";
}

MeanKind mean_from_string(std::string_view name) {
  if (name == "zero") return MeanKind::kZero;
  if (name == "constant") return MeanKind::kConstant;
  if (name == "sigmoid") return MeanKind::kSigmoid;
  throw UsageError("unknown mean function '" + std::string(name) +
                   "' (expected sigmoid, constant or zero)");
}

std::size_t MeanFunction::parameter_count() const {
  switch (kind) {
    case MeanKind::kZero:
      return 0;
    case MeanKind::kConstant:
      return 1;
    case MeanKind::kSigmoid:
      return 3;
  }
  return 0;
}

namespace {
double logistic(double t) {
  return 1.0 / (1.0 + std::exp(-t));
}
}  // namespace

double MeanFunction::value(std::span<const double> x, std::span<const double> params) const {
  switch (kind) {
    case MeanKind::kZero:
      return 0.0;
    case MeanKind::kConstant:
      return params[0];
    case MeanKind::kSigmoid:
      return params[0] * logistic(params[1] * (x[input_index] - params[2]));
  }
  return 0.0;
}

void MeanFunction::parameter_gradient(std::span<const double> x, std::span<const double> params,
                                      std::span<double> out) const {
  if (kind == MeanKind::kConstant) {
    out[0] = 1.0;
  } else if (kind == MeanKind::kSigmoid) {
    const double d = x[input_index] - params[2];
    const double s = logistic(params[1] * d);
    const double ds = s * (1.0 - s);
    out[0] = s;
    out[1] = params[0] * ds * d;
    out[2] = -params[0] * ds * params[1];
  }
}

double MeanFunction::input_derivative(std::span<const double> x, std::span<const double> params,
                                      std::size_t j) const {
  if (kind != MeanKind::kSigmoid || j != input_index) return 0.0;
  const double s = logistic(params[1] * (x[input_index] - params[2]));
  return params[0] * s * (1.0 - s) * params[1];
}

}  // namespace granular::gpr
