#pragma once
// The scale pipeline, one call per ADC sample (1 kHz):
//   raw counts -> Hampel spike rejection (counts) -> calibration to gross mg
//     -> Butterworth low-pass (10 Hz default) -> stability detector     => filtered, stable
//     -> settled-value estimator (on the unfiltered gross mg)           => settled estimate
// Net values subtract the tare. Zero, span calibration and tare act on the low-passed
// value and are refused unless the reading is stable.
#include <cstdint>

#include "granular/firmware/calibration.hpp"
#include "granular/firmware/low_pass_filter.hpp"
#include "granular/firmware/settled_estimator.hpp"
#include "granular/firmware/spike_filter.hpp"
#include "granular/firmware/stability_detector.hpp"

namespace granular::firmware {

struct ScaleReading {
  float filtered_mg = 0.0F;  ///< net, low-passed
  bool stable = false;
  float settled_mg = 0.0F;  ///< net settled estimate (filtered value while not valid)
  bool settled_valid = false;
  float settled_standard_error_mg = 0.0F;
};

struct ScalePipelineConfig {
  float sample_rate_hz = 1000.0F;
  float low_pass_corner_hz = 10.0F;
  float spike_threshold_sigmas = 3.0F;
  std::int32_t spike_floor_counts = 30;
  StabilityConfig stability{};
  SettledEstimatorConfig settled{};
};

class ScalePipeline {
 public:
  /// Builds the pipeline with defaults (a ScalePipelineConfig{}), which are valid.
  ScalePipeline();

  /// Applies a whole configuration; returns false (nothing changed) if any part is invalid.
  bool configure(const ScalePipelineConfig& config);
  /// Changes only the low-pass corner / the stability thresholds / the estimator; false and
  /// nothing changed if invalid.
  bool set_low_pass_corner(float corner_hz);
  bool set_stability(const StabilityConfig& config);
  bool set_settled(const SettledEstimatorConfig& config);
  [[nodiscard]] const ScalePipelineConfig& config() const { return config_; }

  /// Processes one raw 24-bit sample. O(1) apart from the stability window evaluation every
  /// 10th sample (O(window)); no allocation; not reentrant.
  void process(std::int32_t raw_counts);
  [[nodiscard]] ScaleReading reading() const;
  [[nodiscard]] float gross_filtered_mg() const { return low_pass_.output(); }
  /// The low-passed reading expressed in ADC counts (for the two-point calibration).
  [[nodiscard]] float filtered_counts() const {
    return low_pass_.output() / calibration_.gain_mg_per_count +
           static_cast<float>(calibration_.offset_counts);
  }
  [[nodiscard]] bool tared() const { return tared_; }
  /// True when the settled estimator has a fit since its last restart (it may not have
  /// converged yet), and that fit's estimate (net mg).
  [[nodiscard]] bool settled_has_fit() const { return settled_.has_fit(); }
  [[nodiscard]] float settled_estimate_net_mg() const { return settled_.estimate_mg() - tare_mg_; }

  /// Sets the persistent calibration (restarts the filters); false if !calibration.valid().
  bool set_calibration(const Calibration& calibration);
  [[nodiscard]] const Calibration& calibration() const { return calibration_; }

  /// Tare: net = 0 at the current filtered value. Refused unless stable.
  CalibrationResult tare();
  /// Zero: the current reading is the empty pan (offset). Refused unless stable.
  CalibrationResult zero();
  /// Span: the current (zeroed) reading is reference_mg. Refused unless stable, or if the
  /// reference is not positive and finite, or the resulting gain is unusable.
  CalibrationResult calibrate_span(float reference_mg);
  [[nodiscard]] float tare_mg() const { return tare_mg_; }

  /// Samples replaced by the spike filter since start (only increases).
  [[nodiscard]] std::uint32_t spikes_rejected() const { return spikes_rejected_; }
  [[nodiscard]] std::uint32_t samples_processed() const { return samples_; }

 private:
  void restart_filters();
  ScalePipelineConfig config_{};
  Calibration calibration_{};
  HampelFilter spike_filter_;
  ButterworthLowPass low_pass_{};
  StabilityDetector stability_{};
  SettledEstimator settled_{};
  float tare_mg_ = 0.0F;
  bool tared_ = false;
  std::uint32_t spikes_rejected_ = 0;
  std::uint32_t samples_ = 0;
};

}  // namespace granular::firmware
