#pragma once
// Stability detection on the low-passed scale signal ("wait until stable").
//
// The low-passed signal is decimated to 100 Hz (the filter's corner is far below 50 Hz, so
// nothing is lost) into a ring of the last window_ms. The window is calm when it is full,
// its standard deviation about its mean is <= max_stddev_mg, the least-squares slope over
// it is within +/- max_slope_mg_per_s and max - min is <= max_range_mg. The reading is
// stable once the window has been calm for hold_ms. Re-evaluated at every decimated
// sample, so the flag rises within 10 ms of the criterion being met.
//
// Over CAN (FilterConfigSet: window, band, hold) the band b maps to max_range = b,
// max_stddev = b / 4 and max_slope = b / (2 window): the drift across one window is at
// most half the band.
#include <cstdint>

namespace granular::firmware {

struct StabilityConfig {
  std::uint16_t window_ms = 200;    ///< 20..1000 ms (multiple of 10 ms, rounded down)
  float max_stddev_mg = 0.02F;      ///< > 0
  float max_slope_mg_per_s = 0.2F;  ///< > 0
  float max_range_mg = 0.08F;       ///< > 0: max - min over the window
  std::uint16_t hold_ms = 0;        ///< 0..60000

  /// The CAN form: window (samples at 1 kHz, rounded down to 10 ms, at least 20), band, hold.
  static StabilityConfig from_band(std::uint16_t window_samples, float band_mg,
                                   std::uint16_t hold_ms);

  /// True if every field is within its documented range and finite.
  [[nodiscard]] bool valid() const;
};

class StabilityDetector {
 public:
  static constexpr int kDecimation = 10;         ///< input samples per window sample (1 kHz in)
  static constexpr int kMaxWindowSamples = 100;  ///< 1000 ms at 100 Hz
  static constexpr float kWindowSamplePeriodS = 0.010F;

  /// Returns false (config unchanged) if `config` is invalid. Resets the window.
  bool configure(const StabilityConfig& config);
  [[nodiscard]] const StabilityConfig& config() const { return config_; }

  /// Feeds one low-passed sample (input rate 1 kHz). Non-finite inputs are ignored.
  /// Cost: O(window) every kDecimation-th call, O(1) otherwise.
  void update(float filtered_mg);
  void reset();

  [[nodiscard]] bool stable() const { return stable_; }
  /// Standard deviation and slope of the last full evaluation (0 before the window fills).
  [[nodiscard]] float stddev_mg() const { return stddev_mg_; }
  [[nodiscard]] float slope_mg_per_s() const { return slope_mg_per_s_; }

 private:
  void evaluate();
  StabilityConfig config_{};
  int window_samples_ = 20;
  float ring_[kMaxWindowSamples] = {};
  int count_ = 0;
  int next_ = 0;
  int decimation_phase_ = 0;
  bool stable_ = false;
  float stddev_mg_ = 0.0F;
  float slope_mg_per_s_ = 0.0F;
  int calm_evaluations_ = 0;
};

}  // namespace granular::firmware
