#pragma once
// The end-effector board's application. The CanNode translates frames into these calls;
// everything here is testable without frames. Reactive: the board calls it with the current
// time from its main loop and its deferred interrupt work; it owns no thread or timer. No
// heap; all state is inside this object.
//
// Node states (protocol::NodeState): boot until start(); standby until an enabling host
// heartbeat (and while heartbeats say actuators_enable = 0); operational while enabling
// heartbeats arrive; failsafe when host heartbeats have been missing longer than the
// timeout (default 200 ms, configurable) after having been operational: the motor stops
// at once, heartbeat_lost is raised (one emergency frame; the latched bit stays until
// clear_faults()); returning heartbeats end failsafe, the motor does not restart by
// itself. fault while an ADC fault is latched. A heartbeat with actuators_enable = 0 or
// host state `stopping` stops the motor at once.
//
// Faults (protocol::ErrorCode): raise_fault() sets the active and latched bits and queues
// one emergency frame; counters in FaultCounters only increase.
#include <cstdint>

#include "granular/firmware/calibration_store.hpp"
#include "granular/firmware/fault_counters.hpp"
#include "granular/firmware/hardware.hpp"
#include "granular/firmware/pulse_engine.hpp"
#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/watchdog_supervisor.hpp"
#include "granular/protocol/enums.hpp"
#include "granular/protocol/messages.hpp"

namespace granular::firmware {

struct Hardware {
  PwmOutput& pwm;
  CanTransmitter& can;
  Watchdog& watchdog;
  NonVolatileStorage& storage;
};

struct ApplicationConfig {
  std::uint8_t node_id = 1;  ///< 0..15
  PulseLimits limits{};
  std::uint32_t host_heartbeat_timeout_ms = 200;
  std::uint32_t adc_timeout_us = 50'000;
  protocol::BoardKind board_kind = protocol::BoardKind::unknown;
  std::uint16_t board_serial = 0;  ///< 0..4095
};

/// Outcome of one point of the two-point calibration.
enum class CalibrationPointResult : std::uint8_t {
  ok = 0,
  not_stable,
  out_of_order,   ///< point 2 without a point 1 first, or a point other than 1 and 2
  invalid,        ///< points too close (< kMinCalibrationSpanCounts) or gain implausible
  bad_reference,  ///< reference mass negative or not finite
};

class Application {
 public:
  static constexpr std::int32_t kAdcMinCounts = -(1 << 23);
  static constexpr std::int32_t kAdcMaxCounts = (1 << 23) - 1;
  static constexpr std::uint32_t kMinHeartbeatTimeoutMs = 20;
  static constexpr std::uint32_t kMaxHeartbeatTimeoutMs = 10'000;
  static constexpr std::int32_t kMinCalibrationSpanCounts = 100;
  static constexpr int kEmergencyQueue = 8;

  /// The hardware objects must outlive the application. Nothing runs until start().
  Application(const Hardware& hardware, const ApplicationConfig& config, ResetCause reset_cause);

  /// Boot: loads the calibration page (defaults + calibration_invalid on failure), raises
  /// watchdog_reset if the watchdog caused this reset, stops the motor -> standby.
  void start(std::uint64_t now_us);
  /// One ADC sample. Out-of-range samples are counted (adc_out_of_range) and ignored;
  /// samples at the converter's full scale raise scale_overload while they last.
  void on_adc_sample(std::int32_t raw_counts, std::uint64_t t_us);
  /// Main-loop step: pulse edges, failsafe, ADC freshness, watchdog. Call at least at
  /// next_deadline_us() and at least every millisecond.
  void poll(std::uint64_t now_us);
  /// Earliest time poll() has something to do (pulse edge, failsafe deadline).
  [[nodiscard]] std::uint64_t next_deadline_us() const;

  // --- actuators (refused with PulseResult::inhibited unless actuators_enabled()) ---
  PulseResult start_train(const PulseTrain& train, std::uint64_t now_us);
  PulseResult start_taps(float duty, std::uint16_t count, std::uint32_t on_time_us,
                         std::uint32_t period_us, float duty_decay, std::uint64_t now_us);
  PulseResult start_continuous(float duty, std::uint32_t timeout_us, std::uint64_t now_us);
  /// Immediate stop; always accepted.
  void stop_motor(std::uint64_t now_us);

  // --- scale (the CanNode waits for a stable reading before calling these) ---
  CalibrationResult tare();
  /// Zero also writes the calibration page (calibration_write_failed counts a failure).
  CalibrationResult zero();
  /// Two-point calibration: point 1 then point 2, each with the mass on the pan (mg).
  /// Point 2 computes gain and offset, applies and persists them.
  CalibrationPointResult calibrate_point(std::uint8_t point, float reference_mg);
  /// Stability criterion; false (nothing changed) if invalid.
  bool set_stability(const StabilityConfig& config);
  bool set_low_pass_corner(float corner_hz);
  /// The pan's dynamics for the settled estimator; persisted. False if out of range.
  bool set_pan_dynamics(float natural_hz, float damping);
  /// Records the day of the calibration (days since 1970-01-01, > 0) in the calibration page.
  /// False (counted as refused) for day 0.
  bool set_calibration_date(std::uint16_t days_since_1970);

  // --- host link ---
  /// A host heartbeat arrived.
  void host_heartbeat(std::uint64_t now_us, bool actuators_enable, protocol::HostState state);
  /// Clears the latched bits in `mask` whose cause has gone; returns the latched mask left.
  std::uint16_t clear_faults(std::uint16_t mask, std::uint64_t now_us);
  /// False if outside kMinHeartbeatTimeoutMs..kMaxHeartbeatTimeoutMs.
  bool set_host_heartbeat_timeout_ms(std::uint32_t timeout_ms);

  // --- faults ---
  /// Sets the active and latched bit of `code`, counts it, and queues one emergency frame
  /// if the bit was not already active.
  void raise_fault(protocol::ErrorCode code, std::uint16_t detail, std::uint64_t now_us);
  /// The cause of `code` has gone (the latched bit stays).
  void resolve_fault(protocol::ErrorCode code);
  /// The oldest emergency not yet sent; false if none.
  bool pop_emergency(protocol::Emergency& out);
  FaultCounters& counters() { return faults_; }
  void count_can_malformed() { count_fault(faults_.can_malformed); }
  void count_can_unknown() { count_fault(faults_.can_unknown); }
  void count_can_bus_off() { count_fault(faults_.can_bus_off); }
  /// A frame the transmitter refused (queue full): counted.
  void count_can_tx_dropped() { count_fault(faults_.can_tx_dropped); }

  // --- state ---
  [[nodiscard]] protocol::NodeState node_state() const { return state_; }
  [[nodiscard]] bool actuators_enabled() const {
    return state_ == protocol::NodeState::operational && enable_;
  }
  [[nodiscard]] std::uint16_t active_faults() const { return active_faults_; }
  [[nodiscard]] std::uint16_t latched_faults() const { return latched_faults_; }
  [[nodiscard]] ScaleReading reading() const { return pipeline_.reading(); }
  [[nodiscard]] const ScalePipeline& pipeline() const { return pipeline_; }
  [[nodiscard]] const PulseEngine& pulse_engine() const { return pulses_; }
  [[nodiscard]] float pwm_duty() const { return pulses_.duty(); }
  [[nodiscard]] const FaultCounters& faults() const { return faults_; }
  [[nodiscard]] std::uint32_t host_heartbeat_timeout_ms() const { return heartbeat_timeout_ms_; }
  [[nodiscard]] ResetCause reset_cause() const { return reset_cause_; }
  [[nodiscard]] CalibrationLoadStatus calibration_status() const { return calibration_status_; }
  /// True when a loaded or newly made calibration is in use (not the defaults).
  [[nodiscard]] bool calibrated() const { return calibrated_; }
  [[nodiscard]] const PersistentCalibration& persistent_calibration() const { return persistent_; }
  [[nodiscard]] const ApplicationConfig& config() const { return config_; }
  [[nodiscard]] bool adc_healthy() const { return adc_healthy_; }
  [[nodiscard]] bool overload() const { return overload_; }
  [[nodiscard]] std::uint64_t start_us() const { return start_us_; }
  [[nodiscard]] std::uint64_t samples_seen() const { return samples_seen_; }
  /// True once point 1 of a two-point calibration has been taken (cleared by point 2).
  [[nodiscard]] bool calibration_point1_taken() const { return point1_valid_; }

  // --- raw sample capture (RawSamplesRequest) ---
  static constexpr std::uint16_t kMaxRawCapture = 1024;
  /// Captures the next `count` raw samples (1..kMaxRawCapture). False if one is running or
  /// count is out of range.
  bool start_raw_capture(std::uint16_t count);
  [[nodiscard]] bool raw_capture_running() const {
    return raw_wanted_ != 0 && raw_taken_ < raw_wanted_;
  }
  [[nodiscard]] bool raw_capture_done() const {
    return raw_wanted_ != 0 && raw_taken_ == raw_wanted_;
  }
  [[nodiscard]] std::uint16_t raw_capture_count() const { return raw_wanted_; }
  [[nodiscard]] std::uint64_t raw_capture_start_us() const { return raw_start_us_; }
  [[nodiscard]] std::int32_t raw_sample(std::uint16_t index) const {
    return index < raw_taken_ ? raw_[index] : 0;
  }
  /// Releases the capture buffer after the batch has been sent.
  void finish_raw_capture() {
    raw_wanted_ = 0;
    raw_taken_ = 0;
  }

 private:
  PulseResult gate(std::uint64_t now_us);
  PulseResult counted(PulseResult r);
  void persist();
  void apply_persistent();
  void update_state(std::uint64_t now_us);
  [[nodiscard]] bool heartbeat_fresh(std::uint64_t now_us) const;

  Hardware hardware_;
  ApplicationConfig config_;
  ResetCause reset_cause_;
  ScalePipeline pipeline_{};
  PulseEngine pulses_;
  WatchdogSupervisor watchdog_;
  FaultCounters faults_{};
  PersistentCalibration persistent_{};
  CalibrationLoadStatus calibration_status_ = CalibrationLoadStatus::blank;
  bool calibrated_ = false;
  protocol::NodeState state_ = protocol::NodeState::boot;
  std::uint32_t heartbeat_timeout_ms_ = 200;
  bool enable_ = false;
  bool was_operational_ = false;
  bool host_seen_ = false;
  std::uint64_t last_heartbeat_us_ = 0;
  bool adc_healthy_ = true;
  bool overload_ = false;
  std::uint32_t thermal_cutoffs_seen_ = 0;
  std::uint16_t active_faults_ = 0;
  std::uint16_t latched_faults_ = 0;
  protocol::Emergency emergencies_[kEmergencyQueue] = {};
  int emergency_head_ = 0;
  int emergency_count_ = 0;
  bool point1_valid_ = false;
  float point1_counts_ = 0.0F;
  float point1_mg_ = 0.0F;
  std::uint64_t start_us_ = 0;
  std::uint64_t samples_seen_ = 0;
  std::int32_t raw_[kMaxRawCapture] = {};
  std::uint16_t raw_wanted_ = 0;
  std::uint16_t raw_taken_ = 0;
  std::uint64_t raw_start_us_ = 0;
};

}  // namespace granular::firmware
