#pragma once
// Settled-value estimator: predicts where the pan will come to rest long before it does.
//
// The pan is a damped second-order system. After the load stops changing its reading is
//     y(t) = m + exp(-sigma t) (B cos(w_d t) + C sin(w_d t)) + noise,
//     sigma = zeta w_n, w_d = w_n sqrt(1 - zeta^2),
// whatever its state when the load stopped changing. With the pan's natural frequency and
// damping known (identified once per pan and stored with the calibration), the model is
// linear in (m, B, C): a recursive least-squares fit on the spike-rejected signal (not the
// low-passed one, whose extra poles and delay would only slow it down), with exponential
// forgetting for slow drift, estimates m after a fraction of the oscillation period instead
// of waiting for the oscillation to die out.
//
// Restart: before each sample is added, it is predicted from the current fit. When
// kRestartRun consecutive prediction errors exceed restart_threshold_mg the load is still
// changing (or the model is wrong) and the fit restarts from this sample (new t = 0).
// Valid: at least min_fit_ms of samples since the restart and the standard error of m
// (from the variance of recent one-step prediction errors and the fit's covariance) <=
// max_standard_error_mg. Cost per sample: about 40 multiply-adds and one 3x3 solve, no allocation.
#include <cstdint>

namespace granular::firmware {

struct SettledEstimatorConfig {
  float pan_natural_hz = 2.5F;     ///< w_n / 2 pi of the pan, 0.1..50 Hz
  float pan_damping = 0.3F;        ///< zeta, 0.02..0.95 (underdamped)
  float sample_rate_hz = 1000.0F;  ///< rate of update() calls, 100..20000
  /// > 0: a prediction error that counts as a change; keep it >= 3.5 x the reading's noise
  /// sigma. Detection latency after a step of S mg is the time the pan needs to move by
  /// this much, plus kRestartRun samples (about 10 ms for S = 50 mg, 35 ms for S = 1 mg).
  float restart_threshold_mg = 0.12F;
  float max_standard_error_mg = 0.02F;  ///< > 0: validity threshold on the estimate
  std::uint16_t min_fit_ms = 80;        ///< >= 10
  float forgetting_time_s = 2.0F;       ///< > 0.1: memory of the fit

  [[nodiscard]] bool valid() const;
};

class SettledEstimator {
 public:
  static constexpr int kRestartRun = 3;
  /// Memory of the residual-variance estimate (prediction errors), seconds.
  static constexpr float kNoiseMemoryS = 0.03F;
  static constexpr std::uint32_t kMinErrorsSeen = 20;

  /// Returns false (config unchanged) if invalid. Restarts the fit.
  bool configure(const SettledEstimatorConfig& config);
  [[nodiscard]] const SettledEstimatorConfig& config() const { return config_; }

  /// Adds one sample (gross mg) at the configured rate. Non-finite samples are ignored.
  void update(float gross_mg);
  /// Forgets the fit (calibration change).
  void restart();

  /// True when estimate_mg() is trustworthy (see the header comment).
  [[nodiscard]] bool valid() const { return valid_; }
  /// Estimated resting value (gross mg); the last sample's value while there is no fit.
  [[nodiscard]] float estimate_mg() const { return estimate_mg_; }
  /// True when a fit exists since the last restart (enough samples to solve it).
  [[nodiscard]] bool has_fit() const { return started_ && have_theta_; }
  [[nodiscard]] float standard_error_mg() const { return standard_error_mg_; }
  /// Samples since the last restart (saturates).
  [[nodiscard]] std::uint32_t samples_since_restart() const { return samples_; }
  /// Restarts since configure() (saturates), for diagnostics.
  [[nodiscard]] std::uint32_t restarts() const { return restarts_; }

 private:
  void start_at(float gross_mg);
  bool solve(float theta[3], float& inverse_00) const;

  SettledEstimatorConfig config_{};
  float decay_re_ = 1.0F, decay_im_ = 0.0F;  // per-sample phasor factor exp((-sigma+i w_d) dt)
  float forgetting_ = 1.0F;
  int min_samples_ = 80;
  // Fit state, in deviations from reference_mg_ (single precision, large gross masses).
  float reference_mg_ = 0.0F;
  float phasor_re_ = 1.0F, phasor_im_ = 0.0F;
  float p_[6] = {};  // symmetric 3x3 normal matrix: 00 01 02 11 12 22
  float r_[3] = {};
  float error_variance_ = 0.0F;
  float noise_forgetting_ = 0.97F;
  std::uint32_t errors_seen_ = 0;
  float weight_ = 0.0F;
  float theta_[3] = {};
  bool have_theta_ = false;
  std::uint32_t samples_ = 0;
  std::uint32_t restarts_ = 0;
  int run_ = 0;
  bool started_ = false;
  bool valid_ = false;
  float estimate_mg_ = 0.0F;
  float standard_error_mg_ = 0.0F;
};

}  // namespace granular::firmware
