#pragma once
// The scale pan under the source container, sampled as raw 24-bit ADC counts.
//
// The pan is a damped second-order system driven by the load L(t) (mg):
//   y'' + 2 zeta wn y' + wn^2 y = wn^2 L,
// integrated in sub-steps of at most 0.5 ms. Defaults (0.8 Hz, zeta 0.8) settle to 2 % of a
// step within about 1 s and to 0.1 % within 2 s. On top: white noise (noise_sd_mg per sample), a
// slow Ornstein- Uhlenbeck drift (drift_sd_mg, drift_time_constant_s), a steady ramp
// (drift_ramp_mg_per_min, 0 by default) and whatever the world adds (impulses of falling
// grains, motion coupling).
//
//   counts = offset_counts + gain_counts_per_mg * (y + drift + noise), rounded, saturated
//            to the signed 24-bit range [-8388608, 8388607].
#include <cstdint>
#include <random>

#include "granular/common/clock.hpp"

namespace granular::world {

struct ScaleConfig {
  double natural_frequency_hz = 0.8;     ///< wn / 2 pi
  double damping_ratio = 0.8;            ///< zeta
  double noise_sd_mg = 0.03;             ///< white noise per sample
  double drift_sd_mg = 0.05;             ///< stationary SD of the slow drift
  double drift_time_constant_s = 120.0;  ///< correlation time of the drift
  /// A steady ramp of the reading from time 0 (mg per minute of the clock; 0: none), on top
  /// of the OU drift: a balance warming up or in a draught.
  double drift_ramp_mg_per_min = 0.0;
  double gain_counts_per_mg = 100.0;   ///< ADC calibration gain
  double offset_counts = 50000.0;      ///< ADC counts at zero load on the pan
  double container_mass_mg = 12000.0;  ///< the (empty) source container on the pan
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

class ScaleModel {
 public:
  static constexpr std::int32_t kAdcMin = -8388608;
  static constexpr std::int32_t kAdcMax = 8388607;

  ScaleModel(const ScaleConfig& config, std::uint64_t seed, double initial_load_mg);

  /// Integrates up to `now` with the current load (no-op if now is not after the last time).
  void advance_to(Nanoseconds now);
  /// Sets the load (mg) from now on: call advance_to(now) first.
  void set_load_mg(double load_mg) { load_mg_ = load_mg; }
  /// An impulse (mg * s): a short force whose time integral, divided by g, is this.
  void add_impulse_mg_s(double impulse_mg_s);
  /// Advances to now and returns one ADC sample (with fresh white noise).
  std::int32_t sample_counts(Nanoseconds now);
  /// The pan's noise-free position (mg) — truth, for tests.
  [[nodiscard]] double displacement_mg() const { return y_mg_; }
  /// The drift in the reading at the last time advanced to (mg): the OU wander plus the ramp.
  [[nodiscard]] double drift_mg() const { return drift_mg_ + ramp_mg_; }
  [[nodiscard]] const ScaleConfig& config() const { return config_; }

 private:
  ScaleConfig config_;
  std::mt19937_64 rng_;
  Nanoseconds t_{0};
  double load_mg_, y_mg_, v_mg_per_s_ = 0.0, drift_mg_ = 0.0, ramp_mg_ = 0.0;
  double wn_;
};

}  // namespace granular::world
