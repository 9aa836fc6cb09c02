#include "granular/firmware/stability_detector.hpp"

#include <cmath>

namespace granular::firmware {

bool StabilityConfig::valid() const {
  return window_ms >= 20 && window_ms <= 1000 && std::isfinite(max_stddev_mg) &&
         max_stddev_mg > 0.0F && std::isfinite(max_slope_mg_per_s) && max_slope_mg_per_s > 0.0F &&
         std::isfinite(max_range_mg) && max_range_mg > 0.0F && hold_ms <= 60000;
}

StabilityConfig StabilityConfig::from_band(std::uint16_t window_samples, float band_mg,
                                           std::uint16_t hold_ms) {
  StabilityConfig c;
  std::uint16_t window = static_cast<std::uint16_t>((window_samples / 10U) * 10U);
  if (window < 20) window = 20;
  if (window > 1000) window = 1000;
  c.window_ms = window;
  c.max_range_mg = band_mg;
  c.max_stddev_mg = band_mg / 4.0F;
  c.max_slope_mg_per_s = band_mg / (2.0F * static_cast<float>(window) * 1e-3F);
  c.hold_ms = hold_ms;
  return c;
}

bool StabilityDetector::configure(const StabilityConfig& config) {
  if (!config.valid()) return false;
  config_ = config;
  window_samples_ = config.window_ms / 10;
  reset();
  return true;
}

void StabilityDetector::reset() {
  count_ = 0;
  next_ = 0;
  decimation_phase_ = 0;
  stable_ = false;
  stddev_mg_ = 0.0F;
  slope_mg_per_s_ = 0.0F;
  calm_evaluations_ = 0;
}

void StabilityDetector::update(float filtered_mg) {
  if (!std::isfinite(filtered_mg)) return;
  if (++decimation_phase_ < kDecimation) return;
  decimation_phase_ = 0;
  ring_[next_] = filtered_mg;
  next_ = (next_ + 1) % window_samples_;
  if (count_ < window_samples_) ++count_;
  if (count_ == window_samples_) evaluate();
}

void StabilityDetector::evaluate() {
  const int n = window_samples_;
  // Oldest sample is at next_. Work in deviations from it so single precision suffices
  // for large gross masses.
  const float reference = ring_[next_];
  float sum = 0.0F;
  float lowest = 0.0F, highest = 0.0F;
  float sum_ti = 0.0F;  // t_i = i - (n - 1) / 2, centred so sum(t_i) = 0
  const float centre = 0.5F * static_cast<float>(n - 1);
  for (int i = 0; i < n; ++i) {
    const float v = ring_[(next_ + i) % n] - reference;
    sum += v;
    lowest = v < lowest ? v : lowest;
    highest = v > highest ? v : highest;
    sum_ti += (static_cast<float>(i) - centre) * v;
  }
  const float mean = sum / static_cast<float>(n);
  float sum_sq = 0.0F;
  for (int i = 0; i < n; ++i) {
    const float d = ring_[(next_ + i) % n] - reference - mean;
    sum_sq += d * d;
  }
  // sum of t_i^2 for centred integer times: n (n^2 - 1) / 12.
  const float nf = static_cast<float>(n);
  const float sum_tt = nf * (nf * nf - 1.0F) / 12.0F;
  slope_mg_per_s_ = (sum_ti / sum_tt) / kWindowSamplePeriodS;
  stddev_mg_ = std::sqrt(sum_sq / nf);
  const bool calm = stddev_mg_ <= config_.max_stddev_mg &&
                    std::fabs(slope_mg_per_s_) <= config_.max_slope_mg_per_s &&
                    highest - lowest <= config_.max_range_mg;
  calm_evaluations_ = calm ? calm_evaluations_ + 1 : 0;
  // hold_ms counts from the first calm evaluation (10 ms per evaluation).
  stable_ = calm && (calm_evaluations_ - 1) * 10 >= static_cast<int>(config_.hold_ms);
}

}  // namespace granular::firmware
