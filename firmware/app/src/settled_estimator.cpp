#include "granular/firmware/settled_estimator.hpp"

#include <cmath>

namespace granular::firmware {
namespace {
constexpr float kTwoPi = 6.28318530718F;
// Ridge on the transient coefficients: keeps the normal matrix invertible once the
// transient basis has decayed to nothing (then B, C -> 0 and m is a weighted mean).
constexpr float kRidge = 1e-4F;
}  // namespace

bool SettledEstimatorConfig::valid() const {
  auto finite = [](float v) { return std::isfinite(v); };
  return finite(pan_natural_hz) && pan_natural_hz >= 0.1F && pan_natural_hz <= 50.0F &&
         finite(pan_damping) && pan_damping >= 0.02F && pan_damping <= 0.95F &&
         finite(sample_rate_hz) && sample_rate_hz >= 100.0F && sample_rate_hz <= 20000.0F &&
         finite(restart_threshold_mg) && restart_threshold_mg > 0.0F &&
         finite(max_standard_error_mg) && max_standard_error_mg > 0.0F && min_fit_ms >= 10 &&
         finite(forgetting_time_s) && forgetting_time_s > 0.1F &&
         pan_natural_hz < 0.2F * sample_rate_hz;
}

bool SettledEstimator::configure(const SettledEstimatorConfig& config) {
  if (!config.valid()) return false;
  config_ = config;
  const float dt = 1.0F / config.sample_rate_hz;
  const float wn = kTwoPi * config.pan_natural_hz;
  const float sigma = config.pan_damping * wn;
  const float wd = wn * std::sqrt(1.0F - config.pan_damping * config.pan_damping);
  const float magnitude = std::exp(-sigma * dt);
  decay_re_ = magnitude * std::cos(wd * dt);
  decay_im_ = magnitude * std::sin(wd * dt);
  forgetting_ = std::exp(-dt / config.forgetting_time_s);
  noise_forgetting_ = std::exp(-dt / kNoiseMemoryS);
  min_samples_ =
      static_cast<int>(static_cast<float>(config.min_fit_ms) * 1e-3F * config.sample_rate_hz);
  if (min_samples_ < 4) min_samples_ = 4;
  restarts_ = 0;
  restart();
  return true;
}

void SettledEstimator::restart() {
  started_ = false;
  valid_ = false;
  samples_ = 0;
  run_ = 0;
}

void SettledEstimator::start_at(float gross_mg) {
  reference_mg_ = gross_mg;
  phasor_re_ = 1.0F;
  phasor_im_ = 0.0F;
  for (float& v : p_) v = 0.0F;
  for (float& v : r_) v = 0.0F;
  weight_ = 0.0F;
  error_variance_ = 0.0F;
  errors_seen_ = 0;
  have_theta_ = false;
  samples_ = 0;
  run_ = 0;
  valid_ = false;
  started_ = true;
  if (restarts_ < 0xFFFFFFFFU) ++restarts_;
}

bool SettledEstimator::solve(float theta[3], float& inverse_00) const {
  // Cholesky of the 3x3 normal matrix (with ridge on B, C).
  const float a00 = p_[0], a01 = p_[1], a02 = p_[2];
  const float a11 = p_[3] + kRidge, a12 = p_[4], a22 = p_[5] + kRidge;
  if (!(a00 > 0.0F)) return false;
  const float l00 = std::sqrt(a00);
  const float l10 = a01 / l00, l20 = a02 / l00;
  const float d11 = a11 - l10 * l10;
  if (!(d11 > 0.0F)) return false;
  const float l11 = std::sqrt(d11);
  const float l21 = (a12 - l20 * l10) / l11;
  const float d22 = a22 - l20 * l20 - l21 * l21;
  if (!(d22 > 0.0F)) return false;
  const float l22 = std::sqrt(d22);
  // Forward then back substitution for theta.
  const float z0 = r_[0] / l00;
  const float z1 = (r_[1] - l10 * z0) / l11;
  const float z2 = (r_[2] - l20 * z0 - l21 * z1) / l22;
  theta[2] = z2 / l22;
  theta[1] = (z1 - l21 * theta[2]) / l11;
  theta[0] = (z0 - l10 * theta[1] - l20 * theta[2]) / l00;
  // (A^-1)_00 = |row 0 of L^-1|^2 ... computed as the squared norm of L^-T e0's first column:
  // solve L w = e0, then (A^-1)_00 = w . w.
  const float w0 = 1.0F / l00;
  const float w1 = -l10 * w0 / l11;
  const float w2 = (-l20 * w0 - l21 * w1) / l22;
  inverse_00 = w0 * w0 + w1 * w1 + w2 * w2;
  return true;
}

void SettledEstimator::update(float gross_mg) {
  if (!std::isfinite(gross_mg)) return;
  if (!started_) start_at(gross_mg);
  const float y = gross_mg - reference_mg_;
  const float f0 = 1.0F, f1 = phasor_re_, f2 = phasor_im_;

  if (have_theta_ && samples_ >= 10U) {
    const float predicted = theta_[0] * f0 + theta_[1] * f1 + theta_[2] * f2;
    const float error = y - predicted;
    // Residual variance from the a-priori prediction errors (short memory): it includes
    // the fit's own error early on, which only makes the validity test more cautious.
    error_variance_ =
        noise_forgetting_ * error_variance_ + (1.0F - noise_forgetting_) * error * error;
    ++errors_seen_;
    if (std::fabs(error) > config_.restart_threshold_mg) {
      if (++run_ >= kRestartRun) {
        start_at(gross_mg);
        update(gross_mg);
        return;
      }
    } else {
      run_ = 0;
    }
  }

  const float l = forgetting_;
  p_[0] = l * p_[0] + f0 * f0;
  p_[1] = l * p_[1] + f0 * f1;
  p_[2] = l * p_[2] + f0 * f2;
  p_[3] = l * p_[3] + f1 * f1;
  p_[4] = l * p_[4] + f1 * f2;
  p_[5] = l * p_[5] + f2 * f2;
  r_[0] = l * r_[0] + f0 * y;
  r_[1] = l * r_[1] + f1 * y;
  r_[2] = l * r_[2] + f2 * y;
  weight_ = l * weight_ + 1.0F;
  if (samples_ < 0xFFFFFFFFU) ++samples_;

  const float next_re = phasor_re_ * decay_re_ - phasor_im_ * decay_im_;
  phasor_im_ = phasor_re_ * decay_im_ + phasor_im_ * decay_re_;
  phasor_re_ = next_re;

  float inverse_00 = 0.0F;
  if (samples_ >= 4U && solve(theta_, inverse_00)) {
    have_theta_ = true;
    standard_error_mg_ = std::sqrt(error_variance_ * inverse_00);
    estimate_mg_ = reference_mg_ + theta_[0];
    // One prediction error beyond the threshold is a 4-sigma noise sample now and then; two
    // in a row mean the load is probably changing.
    valid_ = samples_ >= static_cast<std::uint32_t>(min_samples_) && run_ <= 1 &&
             errors_seen_ >= kMinErrorsSeen && standard_error_mg_ <= config_.max_standard_error_mg;
  } else {
    estimate_mg_ = gross_mg;
    valid_ = false;
  }
}

}  // namespace granular::firmware
