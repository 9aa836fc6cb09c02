#include "granular/firmware/application.hpp"

namespace granular::firmware {
namespace {
constexpr std::uint64_t kNever = 0xFFFFFFFFFFFFFFFFULL;
}

Application::Application(const Hardware& hardware, const ApplicationConfig& config,
                         ResetCause reset_cause)
    : hardware_(hardware),
      config_(config),
      reset_cause_(reset_cause),
      pulses_(hardware.pwm, config.limits),
      watchdog_(hardware.watchdog, config.adc_timeout_us) {
  if (!set_host_heartbeat_timeout_ms(config.host_heartbeat_timeout_ms)) {
    heartbeat_timeout_ms_ = 200;
  }
}

void Application::apply_persistent() {
  ScalePipelineConfig c = pipeline_.config();
  c.low_pass_corner_hz = persistent_.low_pass_corner_hz;
  c.settled.pan_natural_hz = persistent_.pan_natural_hz;
  c.settled.pan_damping = persistent_.pan_damping;
  if (!pipeline_.configure(c)) {
    persistent_ = PersistentCalibration{};
    pipeline_.configure(ScalePipelineConfig{});
  }
  pipeline_.set_calibration(persistent_.scale);
}

void Application::start(std::uint64_t now_us) {
  pulses_.stop(now_us);
  const CalibrationLoad load = load_calibration(hardware_.storage);
  calibration_status_ = load.status;
  persistent_ = load.calibration;
  if (load.status != CalibrationLoadStatus::ok) count_fault(faults_.calibration_invalid);
  apply_persistent();
  watchdog_.start(now_us);
}

void Application::on_adc_sample(std::int32_t raw_counts, std::uint64_t t_us) {
  if (raw_counts < kAdcMinCounts || raw_counts > kAdcMaxCounts) {
    count_fault(faults_.adc_out_of_range);
    return;
  }
  watchdog_.adc_alive(t_us);
  pipeline_.process(raw_counts);
}

bool Application::host_heartbeat_fresh(std::uint64_t now_us) const {
  return host_seen_ && now_us - last_host_heartbeat_us_ <= std::uint64_t{heartbeat_timeout_ms_} * 1000U;
}

void Application::poll(std::uint64_t now_us) {
  pulses_.update(now_us);
  if (pulses_.thermal_cutoffs() != thermal_cutoffs_seen_) {
    faults_.thermal_cutoffs += pulses_.thermal_cutoffs() - thermal_cutoffs_seen_;
    thermal_cutoffs_seen_ = pulses_.thermal_cutoffs();
  }
  if (host_seen_ && !failsafe_latched_ && !host_heartbeat_fresh(now_us)) {
    failsafe_latched_ = true;
    count_fault(faults_.heartbeat_timeouts);
    pulses_.set_inhibited(true, now_us);
  }
  const bool adc_ok = watchdog_.healthy(now_us);
  if (adc_healthy_ && !adc_ok) count_fault(faults_.adc_timeouts);
  adc_healthy_ = adc_ok;
  if (!watchdog_.feed_if_healthy(now_us)) count_fault(faults_.watchdog_withheld);
}

std::uint64_t Application::next_deadline_us() const {
  std::uint64_t next = pulses_.next_edge_us();
  if (host_seen_ && !failsafe_latched_) {
    const std::uint64_t failsafe =
        last_host_heartbeat_us_ + std::uint64_t{heartbeat_timeout_ms_} * 1000U + 1U;
    if (failsafe < next) next = failsafe;
  }
  return next == kNever ? kNever : next;
}

PulseResult Application::counted(PulseResult r) {
  if (r != PulseResult::ok) count_fault(faults_.commands_refused);
  return r;
}

CalibrationResult Application::counted(CalibrationResult r) {
  if (r != CalibrationResult::ok) count_fault(faults_.commands_refused);
  return r;
}

PulseResult Application::start_train(const PulseTrain& train, std::uint64_t now_us) {
  if (failsafe_latched_ || !host_heartbeat_fresh(now_us)) return counted(PulseResult::inhibited);
  return counted(pulses_.start_train(train, now_us));
}

PulseResult Application::start_taps(float duty, std::uint16_t count, std::uint64_t now_us) {
  if (failsafe_latched_ || !host_heartbeat_fresh(now_us)) return counted(PulseResult::inhibited);
  return counted(pulses_.start_taps(duty, count, now_us));
}

PulseResult Application::start_continuous(float duty, std::uint32_t timeout_us,
                                          std::uint64_t now_us) {
  if (failsafe_latched_ || !host_heartbeat_fresh(now_us)) return counted(PulseResult::inhibited);
  return counted(pulses_.start_continuous(duty, timeout_us, now_us));
}

void Application::stop_motor(std::uint64_t now_us) { pulses_.stop(now_us); }

void Application::persist() {
  if (!save_calibration(hardware_.storage, persistent_)) {
    count_fault(faults_.calibration_write_failed);
  }
}

CalibrationResult Application::tare() { return counted(pipeline_.tare()); }

CalibrationResult Application::zero() {
  const CalibrationResult r = pipeline_.zero();
  if (r == CalibrationResult::ok) {
    persistent_.scale = pipeline_.calibration();
    persist();
  }
  return counted(r);
}

CalibrationResult Application::calibrate_span(float reference_mg) {
  const CalibrationResult r = pipeline_.calibrate_span(reference_mg);
  if (r == CalibrationResult::ok) {
    persistent_.scale = pipeline_.calibration();
    persist();
  }
  return counted(r);
}

bool Application::set_low_pass_corner(float corner_hz) {
  if (corner_hz > 200.0F || !pipeline_.set_low_pass_corner(corner_hz)) {
    count_fault(faults_.commands_refused);
    return false;
  }
  persistent_.low_pass_corner_hz = corner_hz;
  persist();
  return true;
}

bool Application::set_stability(const StabilityConfig& config) {
  if (!pipeline_.set_stability(config)) {
    count_fault(faults_.commands_refused);
    return false;
  }
  return true;
}

bool Application::set_pan_dynamics(float natural_hz, float damping) {
  SettledEstimatorConfig c = pipeline_.config().settled;
  c.pan_natural_hz = natural_hz;
  c.pan_damping = damping;
  if (!pipeline_.set_settled(c)) {
    count_fault(faults_.commands_refused);
    return false;
  }
  persistent_.pan_natural_hz = natural_hz;
  persistent_.pan_damping = damping;
  persist();
  return true;
}

void Application::host_heartbeat(std::uint64_t now_us) {
  host_seen_ = true;
  last_host_heartbeat_us_ = now_us;
}

bool Application::clear_failsafe(std::uint64_t now_us) {
  if (!failsafe_latched_) return true;
  if (!host_heartbeat_fresh(now_us)) {
    count_fault(faults_.commands_refused);
    return false;
  }
  failsafe_latched_ = false;
  pulses_.set_inhibited(false, now_us);
  return true;
}

bool Application::set_host_heartbeat_timeout_ms(std::uint32_t timeout_ms) {
  if (timeout_ms < kMinHeartbeatTimeoutMs || timeout_ms > kMaxHeartbeatTimeoutMs) return false;
  heartbeat_timeout_ms_ = timeout_ms;
  return true;
}

}  // namespace granular::firmware
