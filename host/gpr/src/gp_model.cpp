#include "granular/gpr/gp_model.hpp"

#include <Eigen/Cholesky>
#ifdef GRANULAR_GPR_HAVE_MVEC
#include <immintrin.h>
#endif
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "blas_threads.hpp"
#include "granular/common/errors.hpp"

namespace granular::gpr {

namespace {

void validate_trial(const ModelSpec& spec, const Trial& t) {
  if (t.inputs.size() != spec.input_count()) {
    throw UsageError("a " + spec.kind + " trial needs " + std::to_string(spec.input_count()) +
                     " inputs, got " + std::to_string(t.inputs.size()));
  }
  for (std::size_t j = 0; j < t.inputs.size(); ++j) {
    if (!std::isfinite(t.inputs[j]))
      throw UsageError("trial input " + spec.input_names[j] + " is not finite");
  }
  if (!std::isfinite(t.outcome_mg))
    throw UsageError("trial outcome " + spec.output_name + " is not finite");
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

#ifdef GRANULAR_GPR_HAVE_BLAS
// BLAS (Debian's libblas.so.3: OpenBLAS's when libopenblas0-pthread is installed). The
// trailing lengths are gfortran's hidden arguments.
extern "C" void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag,
                       const int* m, const int* n, const double* alpha, const double* a,
                       const int* lda, double* b, const int* ldb, std::size_t, std::size_t,
                       std::size_t, std::size_t);
#endif

#ifdef GRANULAR_GPR_HAVE_MVEC
// glibc's vector exp (libmvec): the SSE2 and AVX2 variants by their vector-ABI names.
extern "C" __m128d _ZGVbN2v_exp(__m128d);
extern "C" __m256d _ZGVdN4v_exp(__m256d);

__attribute__((target("avx2"))) void exp_in_place_avx2(double* v, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(v + i, _ZGVdN4v_exp(_mm256_loadu_pd(v + i)));
  for (; i < n; ++i) v[i] = std::exp(v[i]);
}

void exp_in_place_sse2(double* v, std::size_t n) {
  std::size_t i = 0;
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(v + i, _ZGVbN2v_exp(_mm_loadu_pd(v + i)));
  for (; i < n; ++i) v[i] = std::exp(v[i]);
}
#endif

// v := exp(v) element by element.
void exp_in_place(Eigen::Ref<Eigen::MatrixXd> v) {
  const auto n = static_cast<std::size_t>(v.size());
#ifdef GRANULAR_GPR_HAVE_MVEC
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) {
    exp_in_place_avx2(v.data(), n);
  } else {
    exp_in_place_sse2(v.data(), n);
  }
#else
  for (std::size_t i = 0; i < n; ++i) v.data()[i] = std::exp(v.data()[i]);
#endif
}

// B := L^-1 B for the lower triangle of l (one solve for all columns of b).
void solve_lower_in_place(const Eigen::MatrixXd& l, Eigen::MatrixXd& b) {
  if (b.size() == 0) return;
#ifdef GRANULAR_GPR_HAVE_BLAS
  detail::use_one_blas_thread();
  const int m = static_cast<int>(b.rows()), n = static_cast<int>(b.cols());
  const int lda = static_cast<int>(l.rows());
  const double one = 1.0;
  dtrsm_("L", "L", "N", "N", &m, &n, &one, l.data(), &lda, b.data(), &m, 1, 1, 1, 1);
#else
  l.triangularView<Eigen::Lower>().solveInPlace(b);
#endif
}

// A' = A + sign * v v^T on the lower factor, entries of v before `first` being zero.
bool rank_one_update(Eigen::MatrixXd& l, Eigen::VectorXd v, Eigen::Index first, double sign) {
  const Eigen::Index m = l.rows();
  for (Eigen::Index k = first; k < m; ++k) {
    const double lkk = l(k, k);
    const double r2 = lkk * lkk + sign * v[k] * v[k];
    if (!(r2 > 0.0)) return false;
    const double r = std::sqrt(r2), c = r / lkk, s = v[k] / lkk;
    l(k, k) = r;
    for (Eigen::Index i = k + 1; i < m; ++i) {
      l(i, k) = (l(i, k) + sign * s * v[i]) / c;
      v[i] = c * v[i] - s * l(i, k);
    }
  }
  return true;
}

}  // namespace

RectifiedMoments rectified_moments(double mu, double s) {
  if (!(s > 0.0)) return {std::max(mu, 0.0), 0.0, mu > 0.0 ? 1.0 : 0.0, 0.0, 0.0, 0.0};
  const double t = mu / s;
  if (t > 9.0) return {mu, s, 1.0, 0.0, 0.0, 1.0};
  if (t < -30.0) return {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  const double phi_cdf = 0.5 * std::erfc(-t / std::numbers::sqrt2);
  const double phi_pdf = std::exp(-0.5 * t * t) / std::sqrt(2.0 * std::numbers::pi);
  const double e = mu * phi_cdf + s * phi_pdf;
  const double e2 = (mu * mu + s * s) * phi_cdf + mu * s * phi_pdf;
  const double var = std::max(e2 - e * e, 1e-300);
  const double sd = std::sqrt(var);
  const double dvar_dmu = 2.0 * e * (1.0 - phi_cdf);
  const double dvar_ds = 2.0 * s * phi_cdf - 2.0 * e * phi_pdf;
  return {e, sd, phi_cdf, phi_pdf, dvar_dmu / (2.0 * sd), dvar_ds / (2.0 * sd)};
}

GpModel GpModel::fit(const ModelSpec& spec, std::vector<Trial> trials, const ModelChoices& choices,
                     const FitOptions& options) {
  if (trials.size() < 2)
    throw UsageError("a fit needs at least 2 trials, got " + std::to_string(trials.size()));
  for (const auto& t : trials) validate_trial(spec, t);
  ModelStructure structure;
  structure.kernel = choices.kernel;
  structure.mean.kind = choices.mean;
  structure.mean.input_index = choices.mean_input.value_or(spec.default_mean_input);
  if (choices.transfer) {
    if (choices.transfer->input_count != spec.input_count())
      throw UsageError("transfer: the prior is of a model with another input count");
    structure = choices.transfer->structure;
  }
  if (structure.mean.input_index >= spec.input_count())
    throw UsageError("mean input index out of range");
  Scaling scaling = Scaling::from_trials(trials, structure.mean.kind == MeanKind::kZero);
  const ReplicateGroups groups = ReplicateGroups::from_trials(trials, scaling);
  FitOptions o = options;
  if (choices.transfer) {
    o.prior = choices.transfer->packed_for(scaling);
    if (!o.initial) o.initial = choices.transfer->initial_for(scaling);
  }
  FitResult r = fit_hyperparameters(structure, groups, o);
  return from_parts(spec, r.structure, std::move(scaling), std::move(r.hyperparameters),
                    std::move(trials), r.report, choices.transfer);
}

GpModel GpModel::from_parts(ModelSpec spec, ModelStructure structure, Scaling scaling,
                            Hyperparameters hyperparameters, std::vector<Trial> trials,
                            FitReport report, std::optional<TransferPrior> transfer) {
  const auto d = static_cast<Eigen::Index>(spec.input_count());
  if (trials.empty()) throw UsageError("a model needs at least one trial");
  for (const auto& t : trials) validate_trial(spec, t);
  if (scaling.x_offset.size() != d || scaling.x_scale.size() != d)
    throw UsageError("scaling has the wrong input count");
  if (hyperparameters.length_scales.size() != d)
    throw UsageError("length_scales has the wrong input count");
  const Eigen::Index slopes = structure.noise == NoiseKind::kLogLinear ? d : 0;
  if (hyperparameters.noise_slopes.size() != slopes)
    throw UsageError("noise_slopes has the wrong size for the noise model");
  if (hyperparameters.mean_parameters.size() !=
      static_cast<Eigen::Index>(structure.mean.parameter_count())) {
    throw UsageError("mean_parameters has the wrong size for the mean function");
  }
  if (!(hyperparameters.signal_variance > 0.0) || !(hyperparameters.noise_variance > 0.0) ||
      !(hyperparameters.length_scales.array() > 0.0).all()) {
    throw UsageError("signal_variance, noise_variance and length_scales must be positive");
  }
  GpModel m;
  m.spec_ = std::move(spec);
  m.structure_ = structure;
  m.scaling_ = std::move(scaling);
  m.hyper_ = std::move(hyperparameters);
  m.trials_ = std::move(trials);
  m.groups_ = ReplicateGroups::from_trials(m.trials_, m.scaling_);
  m.report_ = std::move(report);
  m.transfer_ = std::move(transfer);
  m.refactorise();
  m.report_.log_marginal_likelihood = m.log_marginal_likelihood();
  return m;
}

void GpModel::refactorise() {
  factor_ = factorise(structure_, hyper_, groups_);
}

void GpModel::update_alpha() {
  const Eigen::Index m = groups_.x.rows();
  Eigen::VectorXd xrow(groups_.x.cols());
  for (Eigen::Index i = 0; i < m; ++i) {
    xrow = groups_.x.row(i).transpose();
    factor_.residual[i] =
        groups_.mean[i] - structure_.mean.value(span_of(xrow), span_of(hyper_.mean_parameters));
  }
  factor_.alpha = factor_.lower.triangularView<Eigen::Lower>().solve(factor_.residual);
  factor_.lower.triangularView<Eigen::Lower>().transpose().solveInPlace(factor_.alpha);
}

double GpModel::log_marginal_likelihood() const {
  return granular::gpr::log_marginal_likelihood(factor_, groups_);
}

std::pair<double, double> GpModel::input_range(std::size_t j) const {
  double lo = trials_.front().inputs[j], hi = lo;
  for (const auto& t : trials_) {
    lo = std::min(lo, t.inputs[j]);
    hi = std::max(hi, t.inputs[j]);
  }
  return {lo, hi};
}

Prediction GpModel::predict(std::span<const double> inputs, bool with_gradients) const {
  const Eigen::Index d = groups_.x.cols(), m = groups_.x.rows();
  Eigen::VectorXd xs(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    xs[j] = (inputs[static_cast<std::size_t>(j)] - scaling_.x_offset[j]) / scaling_.x_scale[j];
  }
  const Eigen::VectorXd inv_ell2 = hyper_.length_scales.array().square().inverse();
  const double sf2 = hyper_.signal_variance;
  Eigen::VectorXd kstar(m);
  Eigen::MatrixXd dk;
  if (with_gradients) dk.resize(m, d);
  const double* x = groups_.x.data();
  for (Eigen::Index i = 0; i < m; ++i) {
    double r2 = 0.0;
    for (Eigen::Index j = 0; j < d; ++j) {
      const double e = xs[j] - x[j * m + i];
      r2 += e * e * inv_ell2[j];
    }
    kstar[i] = sf2 * kernel_profile(structure_.kernel, r2);
    if (with_gradients) {
      const double kp = 2.0 * sf2 * kernel_profile_dr2(structure_.kernel, r2);
      for (Eigen::Index j = 0; j < d; ++j) dk(i, j) = kp * (xs[j] - x[j * m + i]) * inv_ell2[j];
    }
  }
  const auto mean_params = span_of(hyper_.mean_parameters);
  const auto xspan = span_of(xs);
  const double mu_s = structure_.mean.value(xspan, mean_params) + kstar.dot(factor_.alpha);
  const Eigen::VectorXd v = factor_.lower.triangularView<Eigen::Lower>().solve(kstar);
  const double var_s = std::max(sf2 - v.squaredNorm(), 0.0);
  const double noise_s = hyper_.noise_variance_at(xs);

  const double ys = scaling_.y_scale, ys2 = ys * ys;
  RectifiedMoments r;
  Prediction p = physical_prediction(mu_s, var_s, noise_s, r);
  if (!with_gradients) return p;

  const Eigen::VectorXd w = factor_.lower.triangularView<Eigen::Lower>().transpose().solve(v);
  const auto n = static_cast<std::size_t>(d);
  p.dmean_dx.resize(n);
  p.dstd_dx.resize(n);
  p.dgaussian_mean_dx.resize(n);
  p.dgaussian_std_dx.resize(n);
  for (Eigen::Index j = 0; j < d; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const double dmu_s =
        structure_.mean.input_derivative(xspan, mean_params, ju) + dk.col(j).dot(factor_.alpha);
    const double dvar_s = -2.0 * dk.col(j).dot(w);
    const double dnoise_s = hyper_.noise_slopes.size() ? noise_s * hyper_.noise_slopes[j] : 0.0;
    const double dmu = ys * dmu_s / scaling_.x_scale[j];
    const double ds = p.gaussian_std_mg > 0.0 ? ys2 * (dvar_s + dnoise_s) /
                                                    (2.0 * p.gaussian_std_mg) / scaling_.x_scale[j]
                                              : 0.0;
    p.dgaussian_mean_dx[ju] = dmu;
    p.dgaussian_std_dx[ju] = ds;
    p.dmean_dx[ju] = r.dmean_dmu * dmu + r.dmean_ds * ds;
    p.dstd_dx[ju] = r.dstd_dmu * dmu + r.dstd_ds * ds;
  }
  return p;
}

Prediction GpModel::physical_prediction(double mu_s, double var_s, double noise_s,
                                        RectifiedMoments& r) const {
  const double ys = scaling_.y_scale, ys2 = ys * ys;
  Prediction p;
  p.gaussian_mean_mg = scaling_.y_offset + ys * mu_s;
  p.latent_std_mg = ys * std::sqrt(var_s);
  p.noise_std_mg = ys * std::sqrt(noise_s);
  p.gaussian_std_mg = std::sqrt(ys2 * (var_s + noise_s));
  r = rectified_moments(p.gaussian_mean_mg, p.gaussian_std_mg);
  p.mean_mg = r.mean;
  p.std_mg = r.std;
  return p;
}

std::vector<Prediction> GpModel::predict_batch(
    const std::vector<std::vector<double>>& inputs) const {
  for (const auto& x : inputs) {
    if (x.size() != spec_.input_count()) throw UsageError("predict_batch: wrong input count");
  }
  const auto d = static_cast<Eigen::Index>(spec_.input_count());
  Eigen::MatrixXd points(d, static_cast<Eigen::Index>(inputs.size()));
  for (std::size_t b = 0; b < inputs.size(); ++b) {
    for (Eigen::Index j = 0; j < d; ++j)
      points(j, static_cast<Eigen::Index>(b)) = inputs[b][static_cast<std::size_t>(j)];
  }
  return predict_batch(points);
}

std::vector<Prediction> GpModel::predict_batch(
    const Eigen::Ref<const Eigen::MatrixXd>& points) const {
  const Eigen::Index d = groups_.x.cols(), m = groups_.x.rows();
  if (points.rows() != d) throw UsageError("predict_batch: wrong input count");
  const Eigen::Index total = points.cols();
  const Eigen::ArrayXd inv_ell2 = hyper_.length_scales.array().square().inverse();
  const double sf2 = hyper_.signal_variance;
  const auto mean_params = span_of(hyper_.mean_parameters);
  std::vector<Prediction> out;
  out.reserve(static_cast<std::size_t>(total));
  // Blocks of up to kBlock points (bounded memory at large m). Per block: the scaled points
  // as columns, the squared distances of all training inputs to all of them built one
  // input at a time down contiguous columns, the kernel matrix K* (m x count) by one
  // vectorised exp, the latent means K*^T alpha as one matrix-vector product, one blocked
  // triangular solve L V = K* for all points, and the latent variances sf2 - |V_b|^2 from
  // V's column norms.
  constexpr Eigen::Index kBlock = 128;
  const Eigen::Index width = std::min(kBlock, total);
  Eigen::MatrixXd xs(d, width), kstar(m, width), sr, e;
  Eigen::VectorXd mu(width), x(d);
  for (Eigen::Index first = 0; first < total; first += kBlock) {
    const Eigen::Index count = std::min(kBlock, total - first);
    xs.resize(d, count);
    for (Eigen::Index j = 0; j < d; ++j) {
      xs.row(j) = (points.row(j).segment(first, count).array() - scaling_.x_offset[j]) /
                  scaling_.x_scale[j];
    }
    kstar.resize(m, count);
    kstar.setZero();
    for (Eigen::Index b = 0; b < count; ++b) {
      auto r2 = kstar.col(b).array();
      for (Eigen::Index j = 0; j < d; ++j)
        r2 += inv_ell2[j] * (groups_.x.col(j).array() - xs(j, b)).square();
    }
    if (structure_.kernel == KernelKind::kSquaredExponential) {
      kstar *= -0.5;
      exp_in_place(kstar);
      kstar *= sf2;
    } else {
      sr.resize(m, count);
      e.resize(m, count);
      sr = (5.0 * kstar.array()).sqrt();
      e = -sr;
      exp_in_place(e);
      kstar = sf2 * (1.0 + sr.array() + (5.0 / 3.0) * kstar.array()) * e.array();
    }
    mu.resize(count);
    mu.noalias() = kstar.transpose() * factor_.alpha;
    solve_lower_in_place(factor_.lower, kstar);
    for (Eigen::Index b = 0; b < count; ++b) {
      x = xs.col(b);
      const double mu_s = structure_.mean.value(span_of(x), mean_params) + mu[b];
      const double var_s = std::max(sf2 - kstar.col(b).squaredNorm(), 0.0);
      RectifiedMoments r;
      out.push_back(physical_prediction(mu_s, var_s, hyper_.noise_variance_at(x), r));
    }
  }
  return out;
}

void GpModel::add_trial(const Trial& trial) {
  validate_trial(spec_, trial);
  trials_.push_back(trial);
  const auto [g, is_new] = groups_.add(trial, scaling_);
  const auto gi = static_cast<Eigen::Index>(g);
  const Eigen::Index m = groups_.x.rows();
  bool ok = true;
  if (is_new) {
    const Eigen::VectorXd xg = groups_.x.row(gi).transpose();
    const double s2 = hyper_.noise_variance_at(xg);
    Eigen::VectorXd k(gi);
    for (Eigen::Index i = 0; i < gi; ++i)
      k[i] = covariance(structure_, hyper_, groups_.x.row(gi), groups_.x.row(i));
    const Eigen::VectorXd l = factor_.lower.triangularView<Eigen::Lower>().solve(k);
    const double d2 = hyper_.signal_variance + s2 + factor_.jitter - l.squaredNorm();
    factor_.group_noise.conservativeResize(m);
    factor_.noise_diag.conservativeResize(m);
    factor_.residual.conservativeResize(m);
    factor_.group_noise[gi] = s2;
    factor_.noise_diag[gi] = s2;
    if (d2 > 1e-12 * hyper_.signal_variance) {
      factor_.lower.conservativeResize(m, m);
      factor_.lower.row(gi).head(gi) = l.transpose();
      factor_.lower.col(gi).head(gi).setZero();
      factor_.lower(gi, gi) = std::sqrt(d2);
    } else {
      ok = false;
    }
  } else {
    const double updated = factor_.group_noise[gi] / groups_.count[gi];
    const double delta = updated - factor_.noise_diag[gi];
    factor_.noise_diag[gi] = updated;
    Eigen::VectorXd v = Eigen::VectorXd::Zero(m);
    v[gi] = std::sqrt(std::abs(delta));
    ok = rank_one_update(factor_.lower, v, gi, delta < 0.0 ? -1.0 : 1.0);
  }
  if (ok) {
    update_alpha();
  } else {
    refactorise();  // ill-conditioned extension: full factorisation with escalating jitter
  }
  report_.log_marginal_likelihood = log_marginal_likelihood();
  ++added_since_fit_;
  if (refit_every_ > 0 && added_since_fit_ >= refit_every_) refit(refit_options_);
}

const FitReport& GpModel::refit(const FitOptions& options) {
  FitOptions o = options;
  o.initial = hyper_;
  if (o.noise == NoiseChoice::kAuto && structure_.noise == NoiseKind::kLogLinear) {
    o.noise = NoiseChoice::kHeteroscedastic;
  }
  Scaling scaling = Scaling::from_trials(trials_, structure_.mean.kind == MeanKind::kZero);
  ReplicateGroups groups = ReplicateGroups::from_trials(trials_, scaling);
  if (transfer_) o.prior = transfer_->packed_for(scaling);
  FitResult r = fit_hyperparameters(structure_, groups, o);
  structure_ = r.structure;
  scaling_ = std::move(scaling);
  groups_ = std::move(groups);
  hyper_ = std::move(r.hyperparameters);
  report_ = r.report;
  refactorise();
  added_since_fit_ = 0;
  return report_;
}

void GpModel::set_refit_schedule(std::size_t trials, FitOptions options) {
  refit_every_ = trials;
  refit_options_ = std::move(options);
}

}  // namespace granular::gpr
