#include "granular/balance/stream_settled_estimator.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granular::balance {

void StreamEstimatorSettings::validate() const {
  auto bad = [](const char* what) {
    throw std::invalid_argument(std::string("stream settled estimator: ") + what);
  };
  if (!(update_rate_hz >= 1.0 && update_rate_hz <= 1000.0)) bad("update_rate_hz must be 1..1000");
  if (!(pan_natural_hz >= 0.05 && pan_natural_hz <= 50.0)) bad("pan_natural_hz must be 0.05..50");
  if (!(pan_damping >= 0.02 && pan_damping <= 0.95)) bad("pan_damping must be 0.02..0.95");
  if (!(readability_mg >= 0.0)) bad("readability_mg must be >= 0");
  if (!(restart_threshold_mg > 0.0)) bad("restart_threshold_mg must be > 0");
  if (restart_run < 1) bad("restart_run must be >= 1");
  if (!(max_standard_error_mg > 0.0)) bad("max_standard_error_mg must be > 0");
  if (min_fit_ms < 0) bad("min_fit_ms must be >= 0");
}

StreamSettledEstimator::StreamSettledEstimator(StreamEstimatorSettings settings)
    : settings_(settings) {
  settings_.validate();
  const double wn = 2.0 * std::numbers::pi * settings_.pan_natural_hz;
  sigma_per_s_ = settings_.pan_damping * wn;
  wd_rad_per_s_ = wn * std::sqrt(1.0 - settings_.pan_damping * settings_.pan_damping);
}

void StreamSettledEstimator::restart() {
  y_.clear();
  have_fit_ = valid_ = false;
  run_ = 0;
}

double StreamSettledEstimator::predict(std::size_t k) const {
  const double t = static_cast<double>(k) / settings_.update_rate_hz;
  const double e = std::exp(-sigma_per_s_ * t);
  return reference_mg_ + theta_[0] +
         e * (theta_[1] * std::cos(wd_rad_per_s_ * t) + theta_[2] * std::sin(wd_rad_per_s_ * t));
}

namespace {
constexpr std::size_t kMaxReadings = 400;
}  // namespace

void StreamSettledEstimator::add(double mass_mg) {
  if (!std::isfinite(mass_mg)) return;
  // Predictions are trusted once a few readings beyond the three parameters are fitted.
  constexpr std::size_t kTrustedAfter = 6;
  if (have_fit_ && y_.size() >= kTrustedAfter) {
    const double error = mass_mg - predict(y_.size());
    run_ = std::fabs(error) > settings_.restart_threshold_mg ? run_ + 1 : 0;
    if (run_ >= settings_.restart_run) {
      restart();
      ++restarts_;
    }
  }
  if (y_.empty()) reference_mg_ = mass_mg;
  y_.push_back(mass_mg - reference_mg_);
  // A long quiet stream: keep the newest readings only. The model is the same from any
  // starting instant (a shifted decaying oscillation is another B, C), so the fit simply
  // starts later.
  if (y_.size() > kMaxReadings)
    y_.erase(y_.begin(), y_.begin() + static_cast<std::ptrdiff_t>(y_.size() - kMaxReadings));
  estimate_mg_ = mass_mg;
  fit();
}

void StreamSettledEstimator::fit() {
  const std::size_t n = y_.size();
  valid_ = false;
  if (n < 4) {
    have_fit_ = false;
    return;
  }
  Eigen::MatrixXd a(static_cast<Eigen::Index>(n), 3);
  Eigen::VectorXd y(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / settings_.update_rate_hz;
    const double e = std::exp(-sigma_per_s_ * t);
    const auto i = static_cast<Eigen::Index>(k);
    a(i, 0) = 1.0;
    a(i, 1) = e * std::cos(wd_rad_per_s_ * t);
    a(i, 2) = e * std::sin(wd_rad_per_s_ * t);
    y(i) = y_[k];
  }
  const Eigen::Matrix3d normal = a.transpose() * a;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  if (ldlt.info() != Eigen::Success) {
    have_fit_ = false;
    return;
  }
  const Eigen::Vector3d theta = ldlt.solve(a.transpose() * y);
  if (!theta.allFinite()) {
    have_fit_ = false;
    return;
  }
  for (int i = 0; i < 3; ++i) theta_[i] = theta(i);
  have_fit_ = true;
  estimate_mg_ = reference_mg_ + theta_[0];
  const double rss = (y - a * theta).squaredNorm();
  const double quantisation_var = settings_.readability_mg * settings_.readability_mg / 12.0;
  const double var = std::max(n > 3 ? rss / static_cast<double>(n - 3) : 0.0, quantisation_var);
  const double inv00 = ldlt.solve(Eigen::Vector3d::UnitX())(0);
  standard_error_mg_ = std::sqrt(std::max(0.0, var * inv00));
  const double fitted_ms = 1000.0 * static_cast<double>(n - 1) / settings_.update_rate_hz;
  valid_ = n >= 6 && fitted_ms >= settings_.min_fit_ms &&
           standard_error_mg_ <= settings_.max_standard_error_mg;
}

}  // namespace granular::balance
