#pragma once
// A stand-in scale pan for the firmware's own tests and benchmarks (until hil/world's pan
// is used): a damped second-order pan carrying a load, read through an ADC with offset,
// gain and Gaussian white noise (seeded, deterministic):
//     x'' + 2 zeta w_n x' + w_n^2 x = w_n^2 load_mg(t)
//     counts = offset + x / gain_mg_per_count + noise,   noise ~ N(0, noise_mg / gain)
// The load is set by the test (steps, ramps, impulses); integrated exactly between samples
// for a piecewise-constant load (matrix exponential of the 2x2 system). Freestanding C++.
#include <cstdint>

#include "granular/firmware/sim/adc_sample_source.hpp"

namespace granular::firmware::sim {

struct PanModelConfig {
  double natural_hz = 2.5;
  double damping = 0.3;
  double noise_mg = 0.03;               ///< standard deviation of the reading's white noise
  std::int32_t offset_counts = 12'000;  ///< counts with the empty pan
  double gain_mg_per_count = 0.01;
  std::uint64_t seed = 1;
  double initial_load_mg = 0.0;  ///< the pan starts at rest with this load
};

class PanModel final : public AdcSampleSource {
 public:
  explicit PanModel(const PanModelConfig& config);
  /// The load from now on (a step). Takes effect from the current model time.
  void set_load_mg(double load_mg) { load_mg_ = load_mg; }
  [[nodiscard]] double load_mg() const { return load_mg_; }
  /// A velocity kick (an impulse from a falling grain), in mg per second of pan velocity.
  void kick(double velocity_mg_per_s) { velocity_ += velocity_mg_per_s; }
  /// Advances to t_us and returns the noisy counts there (clamped to 24 bits).
  std::int32_t sample_counts(std::uint64_t t_us) override;
  /// The noiseless pan reading (mg) at the last sample time.
  [[nodiscard]] double position_mg() const { return position_; }

 private:
  void advance(double dt_s);
  double gaussian();
  PanModelConfig config_;
  double load_mg_;
  double position_;
  double velocity_ = 0.0;
  std::uint64_t t_us_ = 0;
  std::uint64_t rng_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace granular::firmware::sim
