#include "granular/gpr/likelihood.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "blas_threads.hpp"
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

Hyperparameters unpack(const ModelStructure& s, std::size_t input_count, const Eigen::VectorXd& t) {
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

#ifdef GRANULAR_GPR_HAVE_LAPACK
// LAPACK (Debian's liblapack.so.3: the reference implementation, or OpenBLAS's when
// libopenblas0-pthread is installed). The trailing length is gfortran's hidden argument.
extern "C" void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info,
                        std::size_t uplo_len);
extern "C" void dpotri_(const char* uplo, const int* n, double* a, const int* lda, int* info,
                        std::size_t uplo_len);
#endif

// Lower Cholesky factor in place of the lower part of a (strict upper part untouched).
bool cholesky_lower_in_place(Eigen::MatrixXd& a) {
  if (a.rows() == 0) return true;
#ifdef GRANULAR_GPR_HAVE_LAPACK
  detail::use_one_blas_thread();
  const int n = static_cast<int>(a.rows());
  const char lower = 'L';
  int info = 0;
  dpotrf_(&lower, &n, a.data(), &n, &info, 1);
  return info == 0;
#else
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(a);
  return llt.info() == Eigen::Success;
#endif
}

// Lower part of (L L^T)^-1 in place of the lower factor L (strict upper part untouched).
void inverse_from_cholesky_in_place(Eigen::MatrixXd& l) {
  if (l.rows() == 0) return;
#ifdef GRANULAR_GPR_HAVE_LAPACK
  detail::use_one_blas_thread();
  const int n = static_cast<int>(l.rows());
  const char lower = 'L';
  int info = 0;
  dpotri_(&lower, &n, l.data(), &n, &info, 1);
  if (info != 0) throw NumericalError("dpotri failed (singular factor)");
#else
  Eigen::MatrixXd x = Eigen::MatrixXd::Identity(l.rows(), l.cols());
  l.triangularView<Eigen::Lower>().solveInPlace(x);
  Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(l.rows(), l.cols());
  inv.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
  l.triangularView<Eigen::Lower>() = inv;
#endif
}

// Squared scaled differences e2(:, c) = ((x_i,c - x_j,c) / ell_c)^2 and r2 = sum_c e2 for the
// rows i = j + 1 .. m - 1 of column j, into the workspace.
void column_distances(const ReplicateGroups& groups, Eigen::Index j, LikelihoodWorkspace& ws) {
  const Eigen::Index m = groups.x.rows(), d = groups.x.cols(), len = m - j - 1;
  auto r2 = ws.r2.head(len);
  r2.setZero();
  for (Eigen::Index c = 0; c < d; ++c) {
    auto e2 = ws.e2.col(c).head(len);
    e2 = (groups.x.col(c).segment(j + 1, len).array() - groups.x(j, c)).square() * ws.inv_ell2[c];
    r2 += e2;
  }
}

// Unit-variance kernel profile at ws.r2 (first len entries) into ws.profile (scalar libm
// exp: with FMA it is as fast as Eigen's vectorised one here).
void column_profile(KernelKind kind, Eigen::Index len, LikelihoodWorkspace& ws) {
  const double* r2 = ws.r2.data();
  double* out = ws.profile.data();
  for (Eigen::Index k = 0; k < len; ++k) out[k] = kernel_profile(kind, r2[k]);
}

// The lower part of f.lower := K + diag(noise_diag) + jitter I.
void fill_covariance(const ModelStructure& s, const Hyperparameters& h,
                     const ReplicateGroups& groups, double jitter, LikelihoodWorkspace& ws) {
  Eigen::MatrixXd& a = ws.factor.lower;
  const Eigen::Index m = groups.x.rows();
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Index len = m - j - 1;
    a(j, j) = h.signal_variance + ws.factor.noise_diag[j] + jitter;
    if (len == 0) continue;
    column_distances(groups, j, ws);
    column_profile(s.kernel, len, ws);
    a.col(j).segment(j + 1, len) = h.signal_variance * ws.profile.head(len).matrix();
    // The kernel also in the strict upper part (row j), kept there for the gradient.
    a.row(j).segment(j + 1, len) = a.col(j).segment(j + 1, len).transpose();
  }
}

// Noise, residuals, the covariance and its Cholesky factor (lower part of f.lower, with
// escalating jitter), and alpha.
void factorise_in_place(const ModelStructure& s, const Hyperparameters& h,
                        const ReplicateGroups& groups, LikelihoodWorkspace& ws) {
  Factorisation& f = ws.factor;
  const Eigen::Index m = groups.x.rows(), d = groups.x.cols();
  ws.inv_ell2 = h.length_scales.array().square().inverse();
  f.group_noise.resize(m);
  f.noise_diag.resize(m);
  f.residual.resize(m);
  ws.xrow.resize(d);
  ws.e2.resize(m, d);
  ws.r2.resize(m);
  ws.profile.resize(m);
  ws.sr.resize(m);
  ws.w.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    ws.xrow = groups.x.row(i).transpose();
    f.group_noise[i] = h.noise_variance_at(ws.xrow);
    f.noise_diag[i] = f.group_noise[i] / groups.count[i];
    f.residual[i] = groups.mean[i] - s.mean.value(span_of(ws.xrow), span_of(h.mean_parameters));
  }
  f.lower.resize(m, m);
  const double mean_diag = h.signal_variance + f.noise_diag.mean();
  double jitter = 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    fill_covariance(s, h, groups, jitter, ws);
    if (cholesky_lower_in_place(f.lower)) {
      f.jitter = jitter;
      f.alpha = f.lower.triangularView<Eigen::Lower>().solve(f.residual);
      f.lower.triangularView<Eigen::Lower>().transpose().solveInPlace(f.alpha);
      return;
    }
    jitter = jitter == 0.0 ? 1e-10 * mean_diag : jitter * 10.0;
  }
  throw NumericalError("covariance not positive definite even with jitter " +
                       std::to_string(jitter / 10.0));
}
}  // namespace

Factorisation factorise(const ModelStructure& s, const Hyperparameters& h,
                        const ReplicateGroups& groups) {
  LikelihoodWorkspace ws;
  factorise_in_place(s, h, groups, ws);
  ws.factor.lower.triangularView<Eigen::StrictlyUpper>().setZero();
  return std::move(ws.factor);
}

double log_marginal_likelihood(const Factorisation& f, const ReplicateGroups& groups) {
  const double log2pi = std::log(2.0 * std::numbers::pi);
  const auto m = static_cast<double>(groups.size());
  double lml =
      -0.5 * f.residual.dot(f.alpha) - f.lower.diagonal().array().log().sum() - 0.5 * m * log2pi;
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
  LikelihoodWorkspace ws;
  return log_marginal_likelihood(s, groups, theta, grad, ws);
}

double log_marginal_likelihood(const ModelStructure& s, const ReplicateGroups& groups,
                               const Eigen::VectorXd& theta, Eigen::VectorXd* grad,
                               LikelihoodWorkspace& ws) {
  const Eigen::Index d = groups.x.cols();
  const Hyperparameters h = unpack(s, static_cast<std::size_t>(d), theta);
  factorise_in_place(s, h, groups, ws);
  const Factorisation& f = ws.factor;
  const double lml = log_marginal_likelihood(f, groups);
  if (grad == nullptr) return lml;

  // The lower part becomes (K + D)^-1.
  Eigen::MatrixXd& a = ws.factor.lower;
  inverse_from_cholesky_in_place(a);
  const Eigen::Index m = groups.x.rows();
  // 0.5 * sum_ij Q_ij dK_ij / dtheta with Q = alpha alpha^T - (K + D)^-1, column by column
  // of the lower triangle (kernel values from the strict upper part): each off-diagonal
  // pair counted once (Q and dK symmetric), the diagonal (where only sf2 acts) with 0.5.
  constexpr int kMaxInputs = 16;
  if (d > kMaxInputs) throw UsageError("at most 16 inputs");
  double acc[kMaxInputs + 1] = {};  // [log sf2, log ell_c]
  const double sf2 = h.signal_variance;
  const bool se = s.kernel == KernelKind::kSquaredExponential;
  double diag_acc = 0.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const double aj = f.alpha[j];
    diag_acc += 0.5 * (aj * aj - a(j, j));
    const Eigen::Index len = m - j - 1;
    if (len == 0) continue;
    column_distances(groups, j, ws);
    auto k = ws.profile.head(len);  // kernel values from the strict upper part
    k = a.row(j).segment(j + 1, len).transpose().array();
    auto w = ws.w.head(len);
    w = f.alpha.segment(j + 1, len).array() * aj - a.col(j).segment(j + 1, len).array();
    acc[0] += (w * k).sum();
    // w * dk/dr2 * -2, so that w dk/dlog(ell_c) = (that) * e2_c.
    if (se) {
      w *= k;
    } else {
      auto r2 = ws.r2.head(len);
      auto sr = ws.sr.head(len);
      sr = (5.0 * r2).sqrt();
      w *= (5.0 / 3.0) * k * (1.0 + sr) / (1.0 + sr + (5.0 / 3.0) * r2);
    }
    for (Eigen::Index c = 0; c < d; ++c) acc[c + 1] += (w * ws.e2.col(c).head(len)).sum();
  }
  acc[0] += diag_acc * sf2;
  const double* alpha = f.alpha.data();
  grad->resize(theta.size());
  Eigen::Index k = 0;
  for (Eigen::Index c = 0; c <= d; ++c) (*grad)[k++] = acc[c];

  // Noise: dLML/dsigma_g^2 = 0.5 Q_gg / n_g - (n_g - 1) / (2 sigma^2) + S_g / (2 sigma^4).
  ws.dnoise.resize(m);
  for (Eigen::Index g = 0; g < m; ++g) {
    const double s2 = f.group_noise[g];
    const double n = groups.count[g];
    const double q = alpha[g] * alpha[g] - a(g, g);
    ws.dnoise[g] = s2 * (0.5 * q / n - 0.5 * (n - 1.0) / s2 + 0.5 * groups.sum_sq[g] / (s2 * s2));
  }
  (*grad)[k++] = ws.dnoise.sum();
  if (s.noise == NoiseKind::kLogLinear) {
    for (Eigen::Index c = 0; c < d; ++c) (*grad)[k++] = ws.dnoise.dot(groups.x.col(c));
  }
  const std::size_t p = s.mean.parameter_count();
  if (p > 0) {
    double pg[8] = {}, total[8] = {};
    if (p > 8) throw UsageError("mean function with more than 8 parameters");
    for (Eigen::Index g = 0; g < m; ++g) {
      ws.xrow = groups.x.row(g).transpose();
      s.mean.parameter_gradient(span_of(ws.xrow), span_of(h.mean_parameters),
                                std::span<double>(pg, p));
      for (std::size_t q = 0; q < p; ++q) total[q] += alpha[g] * pg[q];
    }
    for (std::size_t q = 0; q < p; ++q) (*grad)[k++] = total[q];
  }
  return lml;
}

}  // namespace granular::gpr
