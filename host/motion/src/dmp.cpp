#include "granular/motion/dmp.hpp"

#include <fmt/format.h>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace granular::motion {

Dmp Dmp::fit(const Demonstration& demo, DmpParameters params) {
  const std::size_t n = demo.t_s.size();
  if (n < 10 || demo.y.size() != n)
    throw std::invalid_argument("DMP fit: need at least 10 samples with values");
  if (params.basis_count < 2 || !(params.alpha > 0) || !(params.alpha_x > 0) ||
      !(params.integration_step_s > 0))
    throw std::invalid_argument("DMP fit: invalid parameters");
  const Eigen::Index dims = demo.y[0].size();
  for (std::size_t k = 0; k < n; ++k) {
    if (demo.y[k].size() != dims) throw std::invalid_argument("DMP fit: rows of different sizes");
    if (k > 0 && !(demo.t_s[k] > demo.t_s[k - 1]))
      throw std::invalid_argument("DMP fit: times must increase");
  }
  Dmp d;
  d.p_ = params;
  d.tau_ = demo.t_s.back() - demo.t_s.front();
  d.y0_ = demo.y.front();
  d.g_ = demo.y.back();
  const int nb = params.basis_count;
  d.centres_.resize(nb);
  d.widths_.resize(nb);
  for (int i = 0; i < nb; ++i) {
    d.centres_[i] = std::exp(-params.alpha_x * i / (nb - 1.0));
  }
  for (int i = 0; i < nb; ++i) {
    const double next = i + 1 < nb ? d.centres_[i + 1] : d.centres_[i - 1];
    const double gap = std::abs(next - d.centres_[i]);
    d.widths_[i] = 1.0 / (gap * gap);  // psi_i = exp(-h_i (x - c_i)^2), overlap ~ one neighbour
  }
  // Uniform resampling (linear interpolation) on m points.
  const std::size_t m = std::max<std::size_t>(n, 200);
  const double dt = d.tau_ / static_cast<double>(m - 1);
  Eigen::MatrixXd y(dims, m);
  std::size_t seg = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const double t = demo.t_s.front() + dt * static_cast<double>(k);
    while (seg + 2 < n && demo.t_s[seg + 1] < t) ++seg;
    const double a =
        std::clamp((t - demo.t_s[seg]) / (demo.t_s[seg + 1] - demo.t_s[seg]), 0.0, 1.0);
    y.col(static_cast<Eigen::Index>(k)) = (1 - a) * demo.y[seg] + a * demo.y[seg + 1];
  }
  const double tau = d.tau_, alpha = params.alpha, beta = alpha / 4;
  Eigen::MatrixXd yd(dims, m), ydd(dims, m);
  for (std::size_t k = 0; k < m; ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const auto km = static_cast<Eigen::Index>(k == 0 ? 0 : k - 1),
               kp = static_cast<Eigen::Index>(k + 1 == m ? k : k + 1);
    yd.col(kk) = (y.col(kp) - y.col(km)) / (dt * static_cast<double>(kp - km));
  }
  for (std::size_t k = 0; k < m; ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const auto km = static_cast<Eigen::Index>(k == 0 ? 0 : k - 1),
               kp = static_cast<Eigen::Index>(k + 1 == m ? k : k + 1);
    ydd.col(kk) = (yd.col(kp) - yd.col(km)) / (dt * static_cast<double>(kp - km));
  }
  d.weights_ = Eigen::MatrixXd::Zero(dims, nb);
  for (Eigen::Index dim = 0; dim < dims; ++dim) {
    for (int i = 0; i < nb; ++i) {
      double num = 0, den = 1e-12;
      for (std::size_t k = 0; k < m; ++k) {
        const auto kk = static_cast<Eigen::Index>(k);
        const double x = std::exp(-params.alpha_x * dt * static_cast<double>(k) / tau);
        const double ft = tau * tau * ydd(dim, kk) -
                          alpha * (beta * (d.g_[dim] - y(dim, kk)) - tau * yd(dim, kk));
        const double psi = std::exp(-d.widths_[i] * (x - d.centres_[i]) * (x - d.centres_[i]));
        num += x * psi * ft;
        den += x * x * psi;
      }
      d.weights_(dim, i) = num / den;
    }
  }
  return d;
}

namespace {
// exp(a) is exactly +0 in double precision for every a below this (the smallest subnormal
// is exp(-744.44)); a basis function this far from x contributes nothing and is skipped,
// which also avoids libm's slow underflow path.
constexpr double kExpUnderflowArg = -746.0;
}  // namespace

void Dmp::forcing_all(double x, double* f) const {
  const Eigen::Index nb = centres_.size(), dims = weights_.rows();
  double den = 1e-12;
  for (Eigen::Index d = 0; d < dims; ++d) f[d] = 0;
  for (Eigen::Index i = 0; i < nb; ++i) {
    const double a = -widths_[i] * (x - centres_[i]) * (x - centres_[i]);
    if (a < kExpUnderflowArg) continue;  // psi_i == 0 exactly
    const double psi = std::exp(a);
    for (Eigen::Index d = 0; d < dims; ++d) f[d] += psi * weights_(d, i);
    den += psi;
  }
  for (Eigen::Index d = 0; d < dims; ++d) f[d] = x * f[d] / den;
}

std::shared_ptr<const Dmp::ForcingTable> Dmp::forcing_table(double tau, double h,
                                                            std::size_t steps) const {
  std::lock_guard<std::mutex> lock(cache_->mutex);
  for (const auto& t : cache_->tables)
    if (t->tau == tau && t->h == h && t->steps >= steps) return t;
  // The canonical system x(t) does not depend on start, goal or scale: integrate it exactly
  // as the rollout used to (x += h * dx) and keep f(x) at every step.
  auto t = std::make_shared<ForcingTable>();
  t->tau = tau;
  t->h = h;
  t->steps = steps;
  const auto dims = static_cast<std::size_t>(weights_.rows());
  t->f.resize(steps * dims);
  double x = 1.0;
  for (std::size_t k = 0; k < steps; ++k) {
    forcing_all(x, t->f.data() + k * dims);
    x += h * (-p_.alpha_x * x / tau);
  }
  if (cache_->tables.size() >= kMaxForcingTables) cache_->tables.erase(cache_->tables.begin());
  cache_->tables.push_back(t);
  return t;
}

std::vector<Eigen::VectorXd> Dmp::rollout(const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                                          double duration_s, double sample_period_s,
                                          const std::optional<Eigen::VectorXd>& scale) const {
  const auto dims = y0_.size();
  if (start.size() != dims || goal.size() != dims || (scale && scale->size() != dims))
    throw std::invalid_argument(fmt::format("DMP rollout: expected {} dimensions", dims));
  if (!(duration_s > 0) || !(sample_period_s > 0))
    throw std::invalid_argument("DMP rollout: duration and period must be > 0");
  Eigen::VectorXd s(dims);
  for (Eigen::Index i = 0; i < dims; ++i) {
    const double demo_disp = g_[i] - y0_[i];
    s[i] = scale ? (*scale)[i]
                 : (std::abs(demo_disp) < p_.min_displacement ? 1.0
                                                              : (goal[i] - start[i]) / demo_disp);
  }
  const double tau = duration_s, alpha = p_.alpha, beta = alpha / 4;
  const auto samples = static_cast<std::size_t>(std::ceil(duration_s / sample_period_s - 1e-9));
  const double step_count_per_sample = std::ceil(sample_period_s / p_.integration_step_s);
  const double h = sample_period_s / step_count_per_sample;
  const int steps_per_sample = static_cast<int>(step_count_per_sample);
  const std::shared_ptr<const ForcingTable> table =
      forcing_table(tau, h, samples * static_cast<std::size_t>(steps_per_sample));
  const double* f = table->f.data();
  const auto ud = static_cast<std::size_t>(dims);
  Eigen::VectorXd y = start, z = Eigen::VectorXd::Zero(dims);
  std::vector<Eigen::VectorXd> out;
  out.reserve(samples + 1);
  out.push_back(y);
  std::size_t step = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    for (int j = 0; j < steps_per_sample; ++j, ++step) {
      for (Eigen::Index i = 0; i < dims; ++i) {
        const double dz = (alpha * (beta * (goal[i] - y[i]) - z[i]) +
                           s[i] * f[step * ud + static_cast<std::size_t>(i)]) /
                          tau;
        z[i] += h * dz;
        y[i] += h * z[i] / tau;
      }
    }
    out.push_back(y);
  }
  return out;
}

}  // namespace granular::motion
