#include "granular/world/scale_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granular::world {

void ScaleConfig::validate() const {
  auto bad = [](const char* what) {
    throw std::invalid_argument(std::string("ScaleConfig: ") + what);
  };
  if (!(natural_frequency_hz > 0.0 && natural_frequency_hz < 100.0))
    bad("natural_frequency_hz must be in (0, 100)");
  if (!(damping_ratio > 0.0 && damping_ratio < 5.0)) bad("damping_ratio must be in (0, 5)");
  if (!(noise_sd_mg >= 0.0)) bad("noise_sd_mg must be >= 0");
  if (!(drift_sd_mg >= 0.0)) bad("drift_sd_mg must be >= 0");
  if (!(drift_time_constant_s > 0.0)) bad("drift_time_constant_s must be > 0");
  if (!(std::abs(drift_ramp_mg_per_min) <= 1000.0))
    bad("drift_ramp_mg_per_min must be in [-1000, 1000]");
  if (!(gain_counts_per_mg > 0.0)) bad("gain_counts_per_mg must be > 0");
  if (!std::isfinite(offset_counts)) bad("offset_counts must be finite");
  if (!(container_mass_mg >= 0.0)) bad("container_mass_mg must be >= 0");
}

ScaleModel::ScaleModel(const ScaleConfig& config, std::uint64_t seed, double initial_load_mg)
    : config_(config), rng_(seed ^ 0x5ca1e0ull), load_mg_(initial_load_mg), y_mg_(initial_load_mg) {
  config_.validate();
  wn_ = 2.0 * std::numbers::pi * config_.natural_frequency_hz;
}

void ScaleModel::advance_to(Nanoseconds now) {
  if (now <= t_) return;
  const double total_s = std::chrono::duration<double>(now - t_).count();
  t_ = now;
  const int steps = std::max(1, static_cast<int>(std::ceil(total_s / 0.0005)));
  const double dt = total_s / steps;
  const double wn2 = wn_ * wn_, c = 2.0 * config_.damping_ratio * wn_;
  for (int i = 0; i < steps; ++i) {  // semi-implicit Euler, stable for wn * dt << 1
    v_mg_per_s_ += (wn2 * (load_mg_ - y_mg_) - c * v_mg_per_s_) * dt;
    y_mg_ += v_mg_per_s_ * dt;
  }
  if (config_.drift_sd_mg > 0.0) {
    const double a = std::exp(-total_s / config_.drift_time_constant_s);
    std::normal_distribution<double> n(0.0, 1.0);
    drift_mg_ = drift_mg_ * a + config_.drift_sd_mg * std::sqrt(1.0 - a * a) * n(rng_);
  }
  if (config_.drift_ramp_mg_per_min != 0.0)
    ramp_mg_ = config_.drift_ramp_mg_per_min * std::chrono::duration<double>(t_).count() / 60.0;
}

void ScaleModel::add_impulse_mg_s(double impulse_mg_s) {
  v_mg_per_s_ += wn_ * wn_ * impulse_mg_s;
}

std::int32_t ScaleModel::sample_counts(Nanoseconds now) {
  advance_to(now);
  double noise = 0.0;
  if (config_.noise_sd_mg > 0.0)
    noise = std::normal_distribution<double>(0.0, config_.noise_sd_mg)(rng_);
  const double counts =
      config_.offset_counts + config_.gain_counts_per_mg * (y_mg_ + drift_mg() + noise);
  const double clamped =
      std::clamp(std::round(counts), static_cast<double>(kAdcMin), static_cast<double>(kAdcMax));
  return static_cast<std::int32_t>(clamped);
}

}  // namespace granular::world
