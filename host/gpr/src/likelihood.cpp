#include "granular/gpr/likelihood.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "granular/common/errors.hpp"

namespace granular::gpr {

std::string_view to_string(NoiseKind kind) {
  return kind == NoiseKind::kHomoscedastic ? "homoscedastic" : "heteroscedastic";
}

NoiseKind noise_from_string(std::string_view name) {
  if (name == "homoscedastic") return NoiseKind::kHomoscedastic;
  if (name == "heteroscedastic") return NoiseKind::kLogLinear;
  throw UsageError("unknown noise model '" + std::string(name) +
                   "' (expected homoscedastic or heteroscedastic)");
}

double Hyperparameters::noise_variance_at(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (noise_slopes.size() == 0) return noise_variance;
  return noise_variance * std::exp(noise_slopes.dot(x));
}

std::size_t packed_size(const ModelStructure& s, std::size_t d) {
  return 2 + d + (s.noise == NoiseKind::kLogLinear ? d : 0) + s.mean.parameter_count();
}

Eigen::VectorXd pack(const ModelStructure& s, const Hyperparameters& h) {
  const auto d = h.length_scales.size();
  Eigen::VectorXd t(static_cast<Eigen::Index>(packed_size(s, static_cast<std::size_t>(d))));
  Eigen::Index k = 0;
  t[k++] = std::log(h.signal_variance);
  for (Eigen::Index j = 0; j < d; ++j) t[k++] = std::log(h.length_scales[j]);
  t[k++] = std::log(h.noise_variance);
  if (s.noise == NoiseKind::kLogLinear) {
    for (Eigen::Index j = 0; j < d; ++j) t[k++] = h.noise_slopes.size() ? h.noise_slopes[j] : 0.0;
  }
  for (Eigen::Index j = 0; j < h.mean_parameters.size(); ++j) t[k++] = h.mean_parameters[j];
  return t;
}

Hyperparameters unpack(const ModelStructure& s, std::size_t input_count,
                       const Eigen::VectorXd& t) {
  const auto d = static_cast<Eigen::Index>(input_count);
  Hyperparameters h;
  Eigen::Index k = 0;
  h.signal_variance = std::exp(t[k++]);
  h.length_scales.resize(d);
  for (Eigen::Index j = 0; j < d; ++j) h.length_scales[j] = std::exp(t[k++]);
  h.noise_variance = std::exp(t[k++]);
  if (s.noise == NoiseKind::kLogLinear) {
    h.noise_slopes.resize(d);
    for (Eigen::Index j = 0; j < d; ++j) h.noise_slopes[j] = t[k++];
  }
  h.mean_parameters.resize(static_cast<Eigen::Index>(s.mean.parameter_count()));
  for (Eigen::Index j = 0; j < h.mean_parameters.size(); ++j) h.mean_parameters[j] = t[k++];
  return h;
}

namespace {
double scaled_r2(const Eigen::Ref<const Eigen::RowVectorXd>& a,
                 const Eigen::Ref<const Eigen::RowVectorXd>& b, const Eigen::VectorXd& inv_ell2) {
  double r2 = 0.0;
  for (Eigen::Index j = 0; j < a.size(); ++j) {
    const double e = a[j] - b[j];
    r2 += e * e * inv_ell2[j];
  }
  return r2;
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}
}  // namespace

double covariance(const ModelStructure& s, const Hyperparameters& h,
                  const Eigen::Ref<const Eigen::RowVectorXd>& a,
                  const Eigen::Ref<const Eigen::RowVectorXd>& b) {
  const Eigen::VectorXd inv_ell2 = h.length_scales.array().square().inverse();
  return h.signal_variance * kernel_profile(s.kernel, scaled_r2(a, b, inv_ell2));
}

namespace {
// Factorises and leaves the noise-free covariance (lower part) in `k`.
Factorisation factorise_keeping_kernel(const ModelStructure& s, const Hyperparameters& h,
                                       const ReplicateGroups& groups, Eigen::MatrixXd& k) {
  const Eigen::Index m = groups.x.rows();
  const Eigen::VectorXd inv_ell2 = h.length_scales.array().square().inverse();
  Factorisation f;
  f.group_noise.resize(m);
  f.noise_diag.resize(m);
  f.residual.resize(m);
  Eigen::VectorXd xrow(groups.x.cols());
  for (Eigen::Index i = 0; i < m; ++i) {
    xrow = groups.x.row(i).transpose();
    f.group_noise[i] = h.noise_variance_at(xrow);
    f.noise_diag[i] = f.group_noise[i] / groups.count[i];
    f.residual[i] = groups.mean[i] - s.mean.value(span_of(xrow), span_of(h.mean_parameters));
  }
  k.resize(m, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = j; i < m; ++i) {
      k(i, j) = h.signal_variance *
                kernel_profile(s.kernel, scaled_r2(groups.x.row(i), groups.x.row(j), inv_ell2));
    }
  }
  const double mean_diag = k.diagonal().mean() + f.noise_diag.mean();
  double jitter = 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    f.lower = k;
    f.lower.diagonal() += f.noise_diag;
    if (jitter > 0.0) f.lower.diagonal().array() += jitter;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(f.lower);
    if (llt.info() == Eigen::Success) {
      f.jitter = jitter;
      f.alpha = llt.solve(f.residual);
      return f;
    }
    jitter = jitter == 0.0 ? 1e-10 * mean_diag : jitter * 10.0;
  }
  throw NumericalError("covariance not positive definite even with jitter " +
                       std::to_string(jitter / 10.0));
}
}  // namespace

Factorisation factorise(const ModelStructure& s, const Hyperparameters& h,
                        const ReplicateGroups& groups) {
  Eigen::MatrixXd k;
  return factorise_keeping_kernel(s, h, groups, k);
}

double log_marginal_likelihood(const Factorisation& f, const ReplicateGroups& groups) {
  const double log2pi = std::log(2.0 * std::numbers::pi);
  const auto m = static_cast<double>(groups.size());
  double lml = -0.5 * f.residual.dot(f.alpha) - f.lower.diagonal().array().log().sum() -
               0.5 * m * log2pi;
  for (Eigen::Index g = 0; g < groups.count.size(); ++g) {
    const double n = groups.count[g];
    const double s2 = f.group_noise[g];
    lml += -0.5 * (n - 1.0) * (log2pi + std::log(s2)) - 0.5 * std::log(n) -
           0.5 * groups.sum_sq[g] / s2;
  }
  return lml;
}

double log_marginal_likelihood(const ModelStructure& s, const ReplicateGroups& groups,
                               const Eigen::VectorXd& theta, Eigen::VectorXd* grad) {
  const std::size_t d = static_cast<std::size_t>(groups.x.cols());
  const auto di = static_cast<Eigen::Index>(d);
  const Hyperparameters h = unpack(s, d, theta);
  Eigen::MatrixXd kernel;
  const Factorisation f = factorise_keeping_kernel(s, h, groups, kernel);
  const double lml = log_marginal_likelihood(f, groups);
  if (grad == nullptr) return lml;

  const Eigen::Index m = groups.x.rows();
  // (K + D)^-1 from the factor: Linv = L^-1, Kinv = Linv^T Linv (lower part).
  Eigen::MatrixXd kinv = Eigen::MatrixXd::Identity(m, m);
  f.lower.triangularView<Eigen::Lower>().solveInPlace(kinv);
  Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(m, m);
  inv.selfadjointView<Eigen::Lower>().rankUpdate(kinv.transpose());
  kinv.resize(0, 0);

  // 0.5 * sum_ij Q_ij dK_ij / dtheta with Q = alpha alpha^T - Kinv, over the lower triangle.
  const Eigen::VectorXd inv_ell2 = h.length_scales.array().square().inverse();
  std::vector<double> acc(d + 1, 0.0);  // [log sf2, log ell_j]
  const double* x = groups.x.data();
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = j; i < m; ++i) {
      const double w = (i == j ? 0.5 : 1.0) * (f.alpha[i] * f.alpha[j] - inv(i, j));
      double r2 = 0.0;
      for (Eigen::Index c = 0; c < di; ++c) {
        const double e = x[c * m + i] - x[c * m + j];
        r2 += e * e * inv_ell2[c];
      }
      if (i == j) {
        acc[0] += w * h.signal_variance;
        continue;
      }
      const double kij = kernel(i, j);
      acc[0] += w * kij;
      const double kp = w * h.signal_variance *
                        kernel_profile_dr2_from_value(s.kernel, r2, kij / h.signal_variance) * -2.0;
      for (Eigen::Index c = 0; c < di; ++c) {
        const double e = x[c * m + i] - x[c * m + j];
        acc[static_cast<std::size_t>(c) + 1] += kp * e * e * inv_ell2[c];
      }
    }
  }
  grad->resize(theta.size());
  Eigen::Index k = 0;
  for (std::size_t c = 0; c < d + 1; ++c) (*grad)[k++] = acc[c];  // Q symmetric: 2 * 0.5

  // Noise: dLML/dsigma_g^2 = 0.5 Q_gg / n_g - (n_g - 1) / (2 sigma^2) + S_g / (2 sigma^4).
  Eigen::VectorXd dnoise(m);
  for (Eigen::Index g = 0; g < m; ++g) {
    const double s2 = f.group_noise[g];
    const double n = groups.count[g];
    const double q = f.alpha[g] * f.alpha[g] - inv(g, g);
    dnoise[g] = s2 * (0.5 * q / n - 0.5 * (n - 1.0) / s2 + 0.5 * groups.sum_sq[g] / (s2 * s2));
  }
  (*grad)[k++] = dnoise.sum();
  if (s.noise == NoiseKind::kLogLinear) {
    for (Eigen::Index c = 0; c < di; ++c) (*grad)[k++] = dnoise.dot(groups.x.col(c));
  }
  const std::size_t p = s.mean.parameter_count();
  if (p > 0) {
    std::vector<double> pg(p), total(p, 0.0);
    Eigen::VectorXd xrow(di);
    for (Eigen::Index g = 0; g < m; ++g) {
      xrow = groups.x.row(g).transpose();
      s.mean.parameter_gradient(span_of(xrow), span_of(h.mean_parameters), pg);
      for (std::size_t q = 0; q < p; ++q) total[q] += f.alpha[g] * pg[q];
    }
    for (std::size_t q = 0; q < p; ++q) (*grad)[k++] = total[q];
  }
  return lml;
}

}  // namespace granular::gpr
