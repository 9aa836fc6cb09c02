#include "granular/firmware/application.hpp"

#include <cmath>

namespace granular::firmware {
namespace {
using protocol::ErrorCode;
using protocol::NodeState;
}  // namespace

Application::Application(const Hardware& hardware, const ApplicationConfig& config,
                         ResetCause reset_cause)
    : hardware_(hardware),
      config_(config),
      reset_cause_(reset_cause),
      pulses_(hardware.pwm, config.limits),
      watchdog_(hardware.watchdog, config.adc_timeout_us) {
  if (!set_host_heartbeat_timeout_ms(config.host_heartbeat_timeout_ms)) heartbeat_timeout_ms_ = 200;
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
  start_us_ = now_us;
  pulses_.stop(now_us);
  const CalibrationLoad load = load_calibration(hardware_.storage);
  calibration_status_ = load.status;
  persistent_ = load.calibration;
  calibrated_ = load.status == CalibrationLoadStatus::ok;
  apply_persistent();
  watchdog_.start(now_us);
  state_ = NodeState::standby;
  if (reset_cause_ == ResetCause::watchdog) {
    raise_fault(ErrorCode::watchdog_reset, 0, now_us);
    resolve_fault(ErrorCode::watchdog_reset);
  }
  if (!calibrated_) {
    count_fault(faults_.calibration_invalid);
    raise_fault(ErrorCode::calibration_invalid, static_cast<std::uint16_t>(load.status), now_us);
  }
}

void Application::on_adc_sample(std::int32_t raw_counts, std::uint64_t t_us) {
  if (raw_counts < kAdcMinCounts || raw_counts > kAdcMaxCounts) {
    count_fault(faults_.adc_out_of_range);
    return;
  }
  ++samples_seen_;
  if (raw_wanted_ != 0 && raw_taken_ < raw_wanted_) {
    if (raw_taken_ == 0) raw_start_us_ = t_us;
    raw_[raw_taken_++] = raw_counts;
  }
  watchdog_.adc_alive(t_us);
  const bool at_full_scale = raw_counts == kAdcMinCounts || raw_counts == kAdcMaxCounts;
  if (at_full_scale && !overload_) raise_fault(ErrorCode::scale_overload, 0, t_us);
  if (!at_full_scale && overload_) resolve_fault(ErrorCode::scale_overload);
  overload_ = at_full_scale;
  pipeline_.process(raw_counts);
}

bool Application::heartbeat_fresh(std::uint64_t now_us) const {
  return host_seen_ && now_us - last_heartbeat_us_ <= std::uint64_t{heartbeat_timeout_ms_} * 1000U;
}

void Application::update_state(std::uint64_t now_us) {
  if (state_ == NodeState::boot) return;
  const bool adc_fault_latched = (latched_faults_ & protocol::fault_bit(ErrorCode::adc_fault)) != 0;
  if (adc_fault_latched) {
    state_ = NodeState::fault;
  } else if (!heartbeat_fresh(now_us)) {
    if (was_operational_ && state_ != NodeState::failsafe) {
      state_ = NodeState::failsafe;
      count_fault(faults_.heartbeat_timeouts);
      raise_fault(ErrorCode::heartbeat_lost, 0, now_us);
    } else if (!was_operational_) {
      state_ = NodeState::standby;
    }
  } else if (enable_) {
    if (state_ == NodeState::failsafe) resolve_fault(ErrorCode::heartbeat_lost);
    state_ = NodeState::operational;
    was_operational_ = true;
  } else {
    if (state_ == NodeState::failsafe) resolve_fault(ErrorCode::heartbeat_lost);
    state_ = NodeState::standby;
  }
  if (!actuators_enabled() && pulses_.active()) pulses_.stop(now_us);
}

void Application::poll(std::uint64_t now_us) {
  pulses_.update(now_us);
  if (pulses_.thermal_cutoffs() != thermal_cutoffs_seen_) {
    faults_.thermal_cutoffs += pulses_.thermal_cutoffs() - thermal_cutoffs_seen_;
    thermal_cutoffs_seen_ = pulses_.thermal_cutoffs();
  }
  const bool adc_ok = watchdog_.healthy(now_us);
  if (adc_healthy_ && !adc_ok) {
    count_fault(faults_.adc_timeouts);
    raise_fault(ErrorCode::adc_fault, 0, now_us);
  }
  if (!adc_healthy_ && adc_ok) resolve_fault(ErrorCode::adc_fault);
  adc_healthy_ = adc_ok;
  update_state(now_us);
  if (!watchdog_.feed_if_healthy(now_us)) count_fault(faults_.watchdog_withheld);
}

std::uint64_t Application::next_deadline_us() const {
  std::uint64_t next = pulses_.next_edge_us();
  if (was_operational_ && state_ != NodeState::failsafe && state_ != NodeState::fault) {
    const std::uint64_t failsafe =
        last_heartbeat_us_ + std::uint64_t{heartbeat_timeout_ms_} * 1000U + 1U;
    if (failsafe < next) next = failsafe;
  }
  return next;
}

PulseResult Application::counted(PulseResult r) {
  if (r != PulseResult::ok) count_fault(faults_.commands_refused);
  return r;
}

PulseResult Application::gate(std::uint64_t now_us) {
  update_state(now_us);
  return actuators_enabled() ? PulseResult::ok : PulseResult::inhibited;
}

PulseResult Application::start_train(const PulseTrain& train, std::uint64_t now_us) {
  if (gate(now_us) != PulseResult::ok) return counted(PulseResult::inhibited);
  return counted(pulses_.start_train(train, now_us));
}

PulseResult Application::start_taps(float duty, std::uint16_t count, std::uint32_t on_time_us,
                                    std::uint32_t period_us, float duty_decay,
                                    std::uint64_t now_us) {
  if (gate(now_us) != PulseResult::ok) return counted(PulseResult::inhibited);
  return counted(pulses_.start_taps(duty, count, on_time_us, period_us, duty_decay, now_us));
}

PulseResult Application::start_continuous(float duty, std::uint32_t timeout_us,
                                          std::uint64_t now_us) {
  if (gate(now_us) != PulseResult::ok) return counted(PulseResult::inhibited);
  return counted(pulses_.start_continuous(duty, timeout_us, now_us));
}

void Application::stop_motor(std::uint64_t now_us) {
  pulses_.stop(now_us);
}

void Application::persist() {
  if (!save_calibration(hardware_.storage, persistent_)) {
    count_fault(faults_.calibration_write_failed);
  }
}

CalibrationResult Application::tare() {
  const CalibrationResult r = pipeline_.tare();
  if (r != CalibrationResult::ok) count_fault(faults_.commands_refused);
  return r;
}

CalibrationResult Application::zero() {
  const CalibrationResult r = pipeline_.zero();
  if (r != CalibrationResult::ok) {
    count_fault(faults_.commands_refused);
    return r;
  }
  persistent_.scale = pipeline_.calibration();
  persist();
  return r;
}

CalibrationPointResult Application::calibrate_point(std::uint8_t point, float reference_mg) {
  if (!std::isfinite(reference_mg) || reference_mg < 0.0F) {
    count_fault(faults_.commands_refused);
    return CalibrationPointResult::bad_reference;
  }
  if (point != 1 && (point != 2 || !point1_valid_)) {
    count_fault(faults_.commands_refused);
    return CalibrationPointResult::out_of_order;
  }
  if (!pipeline_.reading().stable) {
    count_fault(faults_.commands_refused);
    return CalibrationPointResult::not_stable;
  }
  const float counts = pipeline_.filtered_counts();
  if (point == 1) {
    point1_counts_ = counts;
    point1_mg_ = reference_mg;
    point1_valid_ = true;
    return CalibrationPointResult::ok;
  }
  point1_valid_ = false;
  const float span_counts = counts - point1_counts_;
  Calibration c;
  c.gain_mg_per_count = (reference_mg - point1_mg_) / span_counts;
  if (!(std::fabs(span_counts) >= static_cast<float>(kMinCalibrationSpanCounts)) || !c.valid() ||
      !(c.gain_mg_per_count > 0.0F)) {
    count_fault(faults_.commands_refused);
    return CalibrationPointResult::invalid;
  }
  c.offset_counts =
      static_cast<std::int32_t>(std::lround(point1_counts_ - point1_mg_ / c.gain_mg_per_count));
  persistent_.scale = c;
  pipeline_.set_calibration(c);
  calibrated_ = true;
  resolve_fault(ErrorCode::calibration_invalid);
  persist();
  return CalibrationPointResult::ok;
}

bool Application::set_stability(const StabilityConfig& config) {
  if (!pipeline_.set_stability(config)) {
    count_fault(faults_.commands_refused);
    return false;
  }
  return true;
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

bool Application::set_calibration_date(std::uint16_t days_since_1970) {
  if (days_since_1970 == 0) {
    count_fault(faults_.commands_refused);
    return false;
  }
  persistent_.calibration_date_days = days_since_1970;
  persist();
  return true;
}

void Application::host_heartbeat(std::uint64_t now_us, bool actuators_enable,
                                 protocol::HostState state) {
  enable_ = actuators_enable && state != protocol::HostState::stopping;
  host_seen_ = true;
  last_heartbeat_us_ = now_us;
  update_state(now_us);
}

std::uint16_t Application::clear_faults(std::uint16_t mask, std::uint64_t now_us) {
  latched_faults_ = static_cast<std::uint16_t>(latched_faults_ & ~(mask & ~active_faults_));
  update_state(now_us);
  return latched_faults_;
}

bool Application::set_host_heartbeat_timeout_ms(std::uint32_t timeout_ms) {
  if (timeout_ms < kMinHeartbeatTimeoutMs || timeout_ms > kMaxHeartbeatTimeoutMs) return false;
  heartbeat_timeout_ms_ = timeout_ms;
  return true;
}

void Application::raise_fault(protocol::ErrorCode code, std::uint16_t detail,
                              std::uint64_t now_us) {
  const std::uint16_t bit = protocol::fault_bit(code);
  const bool was_active = (active_faults_ & bit) != 0;
  active_faults_ = static_cast<std::uint16_t>(active_faults_ | bit);
  latched_faults_ = static_cast<std::uint16_t>(latched_faults_ | bit);
  if (was_active) return;
  if (code == ErrorCode::adc_fault) state_ = NodeState::fault;
  protocol::Emergency e;
  e.error_code = code;
  e.node_state = state_;
  e.detail = detail;
  e.uptime_ms = static_cast<std::uint32_t>((now_us - start_us_) / 1000U);
  if (emergency_count_ == kEmergencyQueue) {  // drop the oldest: the newest matters more
    emergency_head_ = (emergency_head_ + 1) % kEmergencyQueue;
    --emergency_count_;
  }
  emergencies_[(emergency_head_ + emergency_count_) % kEmergencyQueue] = e;
  ++emergency_count_;
}

void Application::resolve_fault(protocol::ErrorCode code) {
  active_faults_ = static_cast<std::uint16_t>(active_faults_ & ~protocol::fault_bit(code));
}

bool Application::start_raw_capture(std::uint16_t count) {
  if (raw_wanted_ != 0 || count == 0 || count > kMaxRawCapture) return false;
  raw_wanted_ = count;
  raw_taken_ = 0;
  return true;
}

bool Application::pop_emergency(protocol::Emergency& out) {
  if (emergency_count_ == 0) return false;
  out = emergencies_[emergency_head_];
  emergency_head_ = (emergency_head_ + 1) % kEmergencyQueue;
  --emergency_count_;
  return true;
}

}  // namespace granular::firmware
