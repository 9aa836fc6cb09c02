#include "granular/firmware/scale_pipeline.hpp"

#include <cmath>

namespace granular::firmware {

ScalePipeline::ScalePipeline() : spike_filter_(3.0F, 30) {
  configure(ScalePipelineConfig{});
}

bool ScalePipeline::configure(const ScalePipelineConfig& config) {
  ButterworthLowPass low_pass;
  StabilityDetector stability;
  SettledEstimator settled;
  SettledEstimatorConfig settled_config = config.settled;
  settled_config.sample_rate_hz = config.sample_rate_hz;
  if (!low_pass.configure(config.low_pass_corner_hz, config.sample_rate_hz) ||
      !stability.configure(config.stability) || !settled.configure(settled_config) ||
      !(config.spike_threshold_sigmas > 0.0F) || config.spike_floor_counts < 0) {
    return false;
  }
  config_ = config;
  config_.settled = settled_config;
  low_pass_ = low_pass;
  stability_ = stability;
  settled_ = settled;
  spike_filter_ = HampelFilter(config.spike_threshold_sigmas, config.spike_floor_counts);
  return true;
}

bool ScalePipeline::set_low_pass_corner(float corner_hz) {
  ScalePipelineConfig c = config_;
  c.low_pass_corner_hz = corner_hz;
  return configure(c);
}

bool ScalePipeline::set_stability(const StabilityConfig& config) {
  ScalePipelineConfig c = config_;
  c.stability = config;
  return configure(c);
}

bool ScalePipeline::set_settled(const SettledEstimatorConfig& config) {
  ScalePipelineConfig c = config_;
  c.settled = config;
  return configure(c);
}

void ScalePipeline::restart_filters() {
  spike_filter_.reset();
  low_pass_.reset();
  stability_.reset();
  settled_.restart();
}

bool ScalePipeline::set_calibration(const Calibration& calibration) {
  if (!calibration.valid()) return false;
  calibration_ = calibration;
  restart_filters();
  return true;
}

void ScalePipeline::process(std::int32_t raw_counts) {
  ++samples_;
  const std::int32_t counts = spike_filter_.filter(raw_counts);
  if (spike_filter_.last_rejected() && spikes_rejected_ < 0xFFFFFFFFU) ++spikes_rejected_;
  const float gross_mg = calibration_.gross_mg(static_cast<float>(counts));
  stability_.update(low_pass_.filter(gross_mg));
  settled_.update(gross_mg);
}

ScaleReading ScalePipeline::reading() const {
  ScaleReading r;
  r.filtered_mg = low_pass_.output() - tare_mg_;
  r.stable = stability_.stable();
  r.settled_valid = settled_.valid();
  r.settled_mg = (r.settled_valid ? settled_.estimate_mg() : low_pass_.output()) - tare_mg_;
  r.settled_standard_error_mg = settled_.standard_error_mg();
  return r;
}

CalibrationResult ScalePipeline::tare() {
  if (!stability_.stable()) return CalibrationResult::not_stable;
  tare_mg_ = low_pass_.output();
  tared_ = true;
  return CalibrationResult::ok;
}

CalibrationResult ScalePipeline::zero() {
  if (!stability_.stable()) return CalibrationResult::not_stable;
  Calibration c = calibration_;
  const float counts_above_offset = low_pass_.output() / c.gain_mg_per_count;
  c.offset_counts += static_cast<std::int32_t>(std::lround(counts_above_offset));
  tare_mg_ = 0.0F;
  tared_ = false;
  set_calibration(c);
  return CalibrationResult::ok;
}

CalibrationResult ScalePipeline::calibrate_span(float reference_mg) {
  if (!std::isfinite(reference_mg) || reference_mg <= 0.0F) {
    return CalibrationResult::invalid_argument;
  }
  if (!stability_.stable()) return CalibrationResult::not_stable;
  const float counts_above_offset = low_pass_.output() / calibration_.gain_mg_per_count;
  Calibration c = calibration_;
  c.gain_mg_per_count = reference_mg / counts_above_offset;
  if (!std::isfinite(counts_above_offset) || !c.valid()) {
    return CalibrationResult::invalid_argument;
  }
  tare_mg_ = 0.0F;
  tared_ = false;
  set_calibration(c);
  return CalibrationResult::ok;
}

}  // namespace granular::firmware
