#pragma once
// The end-effector board's application, independent of the CAN protocol's wire format
// (the CanNode translates frames into these calls). Reactive: the board calls it with the
// current time from its main loop and its deferred interrupt work; it owns no thread or
// timer. No heap; all state is inside this object (about 2 KiB).
//
// Failsafe: the host's heartbeat (host_heartbeat()) arms it. Motor commands are refused
// (PulseResult::inhibited) unless a host heartbeat arrived within the timeout (default
// 200 ms). When it has been missing longer, the motor stops at once, heartbeat_timeouts
// counts, and failsafe_latched() stays true (reported in the status) until the host
// clears it with clear_failsafe() while its heartbeat is fresh again.
#include <cstdint>

#include "granular/firmware/calibration_store.hpp"
#include "granular/firmware/fault_counters.hpp"
#include "granular/firmware/hardware.hpp"
#include "granular/firmware/pulse_engine.hpp"
#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/watchdog_supervisor.hpp"

namespace granular::firmware {

struct Hardware {
  PwmOutput& pwm;
  CanTransmitter& can;
  Watchdog& watchdog;
  NonVolatileStorage& storage;
};

struct ApplicationConfig {
  std::uint8_t node_id = 1;
  PulseLimits limits{};
  std::uint32_t host_heartbeat_timeout_ms = 200;
  std::uint32_t adc_timeout_us = 50'000;
};

class Application {
 public:
  static constexpr std::int32_t kAdcMinCounts = -(1 << 23);
  static constexpr std::int32_t kAdcMaxCounts = (1 << 23) - 1;
  static constexpr std::uint32_t kMinHeartbeatTimeoutMs = 20;
  static constexpr std::uint32_t kMaxHeartbeatTimeoutMs = 10'000;

  /// The hardware objects must outlive the application. Nothing runs until start().
  Application(const Hardware& hardware, const ApplicationConfig& config, ResetCause reset_cause);

  /// Boot: loads the calibration page (defaults and calibration_invalid on failure),
  /// configures the pipeline, stops the motor, starts the watchdog policy.
  void start(std::uint64_t now_us);
  /// One ADC sample (from the data-ready interrupt's deferred work). Samples outside the
  /// 24-bit range are counted and ignored.
  void on_adc_sample(std::int32_t raw_counts, std::uint64_t t_us);
  /// Main-loop step: pulse edges, failsafe, ADC freshness, watchdog. Call at least at
  /// next_deadline_us() and at least every millisecond.
  void poll(std::uint64_t now_us);
  /// Earliest time poll() has something to do (pulse edge, failsafe deadline).
  [[nodiscard]] std::uint64_t next_deadline_us() const;

  // --- commands (typed results; a refusal counts commands_refused) ---
  PulseResult start_train(const PulseTrain& train, std::uint64_t now_us);
  PulseResult start_taps(float duty, std::uint16_t count, std::uint64_t now_us);
  PulseResult start_continuous(float duty, std::uint32_t timeout_us, std::uint64_t now_us);
  /// Immediate stop; always accepted (even with the failsafe latched).
  void stop_motor(std::uint64_t now_us);
  CalibrationResult tare();
  /// Zero and span calibration also write the calibration page (calibration_write_failed
  /// counts a failed write; the RAM calibration is still applied).
  CalibrationResult zero();
  CalibrationResult calibrate_span(float reference_mg);
  /// Filter configuration; false (and refused count) if out of range.
  bool set_low_pass_corner(float corner_hz);
  bool set_stability(const StabilityConfig& config);
  /// The pan's dynamics for the settled estimator; also persisted. False if out of range.
  bool set_pan_dynamics(float natural_hz, float damping);

  /// A heartbeat from the host arrived.
  void host_heartbeat(std::uint64_t now_us);
  /// Clears a latched failsafe. False (still latched) unless the host's heartbeat is fresh.
  bool clear_failsafe(std::uint64_t now_us);
  /// False if outside kMinHeartbeatTimeoutMs..kMaxHeartbeatTimeoutMs.
  bool set_host_heartbeat_timeout_ms(std::uint32_t timeout_ms);

  // --- counters to report (CanNode) ---
  void count_can_malformed() { count_fault(faults_.can_malformed); }
  void count_can_unknown() { count_fault(faults_.can_unknown); }
  void count_can_bus_off() { count_fault(faults_.can_bus_off); }
  void count_can_tx_dropped() { count_fault(faults_.can_tx_dropped); }

  // --- state ---
  [[nodiscard]] ScaleReading reading() const { return pipeline_.reading(); }
  [[nodiscard]] const ScalePipeline& pipeline() const { return pipeline_; }
  [[nodiscard]] const PulseEngine& pulse_engine() const { return pulses_; }
  [[nodiscard]] float pwm_duty() const { return pulses_.duty(); }
  [[nodiscard]] const FaultCounters& faults() const { return faults_; }
  [[nodiscard]] bool failsafe_latched() const { return failsafe_latched_; }
  [[nodiscard]] bool host_heartbeat_fresh(std::uint64_t now_us) const;
  [[nodiscard]] std::uint32_t host_heartbeat_timeout_ms() const { return heartbeat_timeout_ms_; }
  [[nodiscard]] ResetCause reset_cause() const { return reset_cause_; }
  [[nodiscard]] CalibrationLoadStatus calibration_status() const { return calibration_status_; }
  [[nodiscard]] const PersistentCalibration& persistent_calibration() const { return persistent_; }
  [[nodiscard]] std::uint8_t node_id() const { return config_.node_id; }
  [[nodiscard]] bool adc_healthy() const { return adc_healthy_; }

 private:
  PulseResult counted(PulseResult r);
  CalibrationResult counted(CalibrationResult r);
  void persist();
  void apply_persistent();

  Hardware hardware_;
  ApplicationConfig config_;
  ResetCause reset_cause_;
  ScalePipeline pipeline_{};
  PulseEngine pulses_;
  WatchdogSupervisor watchdog_;
  FaultCounters faults_{};
  PersistentCalibration persistent_{};
  CalibrationLoadStatus calibration_status_ = CalibrationLoadStatus::blank;
  std::uint32_t heartbeat_timeout_ms_ = 200;
  bool host_seen_ = false;
  std::uint64_t last_host_heartbeat_us_ = 0;
  bool failsafe_latched_ = false;
  bool adc_healthy_ = true;
  std::uint32_t thermal_cutoffs_seen_ = 0;
};

}  // namespace granular::firmware
