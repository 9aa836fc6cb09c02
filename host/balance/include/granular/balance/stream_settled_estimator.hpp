#pragma once
// The host's settled-value estimate on a balance's dynamic stream (`SIR`): where the reading
// will come to rest, long before the balance itself calls it stable.
//
// The same model as the board's settled-value estimator (firmware/app: settled_estimator.hpp),
// in double precision and on the balance's own update rate (10..100 readings per second
// instead of the board's 1 kHz ADC): once the load stops changing, the pan's reading is
//     y(t) = m + exp(-sigma t) (B cos(w_d t) + C sin(w_d t)) + noise,
//     sigma = zeta w_n, w_d = w_n sqrt(1 - zeta^2),
// linear in (m, B, C) when the pan's natural frequency and damping are known (identified
// once per pan). Every reading since the last restart is fitted by least squares (a few
// dozen readings: a 3x3 solve). Before a reading is added it is predicted from the fit;
// `restart_run` consecutive errors above `restart_threshold_mg` mean the load changed and
// the fit restarts at that reading. Valid once `min_fit_ms` of readings are fitted and the
// standard error of m (residual variance, at least the display's quantisation, times the
// fit's covariance) is at most `max_standard_error_mg`.
//
// Time is the balance's: reading k after a restart is at k / update_rate_hz (a balance sends
// its stream at a fixed rate; the host's arrival times only add network jitter).
#include <cstdint>
#include <vector>

namespace granular::balance {

struct StreamEstimatorSettings {
  double update_rate_hz = 20.0;         ///< the balance's SIR rate, 1..1000
  double pan_natural_hz = 0.8;          ///< w_n / 2 pi of what the balance shows, 0.05..50 Hz
  double pan_damping = 0.8;             ///< zeta, 0.02..0.95 (underdamped)
  double readability_mg = 0.1;          ///< the balance's display step (its quantisation noise)
  double restart_threshold_mg = 0.25;   ///< > 0; a prediction error that counts as a change
  int restart_run = 2;                  ///< >= 1
  double max_standard_error_mg = 0.05;  ///< > 0
  int min_fit_ms = 300;                 ///< >= 0; and at least 6 readings
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

class StreamSettledEstimator {
 public:
  explicit StreamSettledEstimator(StreamEstimatorSettings settings);
  /// Adds the next reading of the stream (mg). Non-finite readings are ignored.
  void add(double mass_mg);
  /// Forgets the fit (the next reading starts a new one).
  void restart();

  [[nodiscard]] bool valid() const { return valid_; }
  /// The estimated resting value, mg; the last reading while there is no fit.
  [[nodiscard]] double estimate_mg() const { return estimate_mg_; }
  [[nodiscard]] double standard_error_mg() const { return standard_error_mg_; }
  /// Restarts so far (detected changes of the load), for callers that wait for a new one.
  [[nodiscard]] std::uint64_t restarts() const { return restarts_; }
  [[nodiscard]] std::size_t readings_since_restart() const { return y_.size(); }
  [[nodiscard]] const StreamEstimatorSettings& settings() const { return settings_; }

 private:
  void fit();
  [[nodiscard]] double predict(std::size_t k) const;

  StreamEstimatorSettings settings_;
  double sigma_per_s_, wd_rad_per_s_;
  std::vector<double> y_;  ///< readings since the restart, in deviations from y_[0]
  double reference_mg_ = 0.0;
  double theta_[3] = {0, 0, 0};
  bool have_fit_ = false, valid_ = false;
  int run_ = 0;
  double estimate_mg_ = 0.0, standard_error_mg_ = 0.0;
  std::uint64_t restarts_ = 0;
};

}  // namespace granular::balance
