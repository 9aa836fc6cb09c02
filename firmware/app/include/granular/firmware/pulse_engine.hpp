#pragma once
// The vibration pulse engine: pulse trains, the finger-tap pattern and continuous mode,
// with limits enforced here whatever the host asks.
//
// Timing: every edge is scheduled from the command's start time (edges do not drift when
// update() is called late); update() applies all edges due up to now, and
// next_edge_us() tells the board when to call it next. Times are in microseconds and the
// command resolution is 100 us (0.1 ms): on/off times must be multiples of 100 us.
//
// Limits (PulseLimits): maximum duty; maximum on time per pulse; continuous mode needs a
// timeout, at most max_continuous_us; a thermal budget: the motor's average duty over any
// thermal_window_us may not exceed max_average_duty. A command outside a limit is refused
// with a PulseResult and changes nothing (never clipped). At acceptance the thermal check
// is conservative: energy already used in the current window plus the command's
// worst-window energy must fit. While running, the window is also measured and the motor
// is cut (thermal_cutoffs counter) if it would ever be exceeded.
#include <cstdint>

#include "granular/firmware/hardware.hpp"

namespace granular::firmware {

struct PulseLimits {
  float max_duty = 0.9F;
  std::uint32_t max_on_time_us = 200'000;  ///< per pulse
  std::uint32_t max_off_time_us = 10'000'000;
  std::uint16_t max_pulse_count = 1000;
  std::uint32_t max_continuous_us = 10'000'000;  ///< continuous mode timeout ceiling
  std::uint32_t thermal_window_us = 1'000'000;   ///< multiple of kThermalBucketUs, <= 64 buckets
  float max_average_duty = 0.5F;                 ///< over the thermal window

  [[nodiscard]] bool valid() const;
};

struct PulseTrain {
  float duty = 0.0F;              ///< 0 < duty <= max_duty
  std::uint32_t on_time_us = 0;   ///< 100 .. max_on_time_us, multiple of 100
  std::uint32_t off_time_us = 0;  ///< 0 .. max_off_time_us, multiple of 100
  std::uint16_t count = 0;        ///< 1 .. max_pulse_count
  /// Each pulse's duty is the previous one's times (1 - duty_decay); 0 <= duty_decay <= 1.
  /// The finger-tap pattern uses it (taps of decaying strength).
  float duty_decay = 0.0F;
};

enum class PulseResult : std::uint8_t {
  ok = 0,
  duty_out_of_range,     ///< duty <= 0, > max_duty or not finite
  on_time_out_of_range,  ///< on time 0, > max_on_time_us or not a multiple of 100 us
  off_time_out_of_range,
  count_out_of_range,
  timeout_out_of_range,  ///< continuous: timeout 0 or > max_continuous_us
  thermal_budget,        ///< the command alone exceeds the thermal budget
  thermal_busy,          ///< it would fit alone, not on top of what ran in the last window
  inhibited,             ///< the failsafe is latched: motor commands refused until cleared
};

/// The default finger-tap pattern: short firm taps, as a finger tapping the scoop.
inline constexpr std::uint32_t kTapOnTimeUs = 8'000;
inline constexpr std::uint32_t kTapOffTimeUs = 72'000;

class PulseEngine {
 public:
  static constexpr std::uint32_t kResolutionUs = 100;
  static constexpr std::uint32_t kThermalBucketUs = 20'000;
  static constexpr int kMaxThermalBuckets = 64;

  /// `pwm` must outlive the engine. If limits are invalid, the defaults are used and
  /// limits_valid() is false.
  PulseEngine(PwmOutput& pwm, const PulseLimits& limits);

  /// Starts a pulse train at now_us (replacing what runs). Refused (nothing changes) if any
  /// field is outside the limits or the thermal budget.
  PulseResult start_train(const PulseTrain& train, std::uint64_t now_us);
  /// Starts `count` finger taps of the given duty (kTapOnTimeUs on, kTapOffTimeUs off).
  PulseResult start_taps(float duty, std::uint16_t count, std::uint64_t now_us);
  /// Finger taps with their own timing: `count` taps of on_time_us every period_us
  /// (start to start, period > on time), each duty_decay weaker than the one before.
  PulseResult start_taps(float duty, std::uint16_t count, std::uint32_t on_time_us,
                         std::uint32_t period_us, float duty_decay, std::uint64_t now_us);
  /// Runs the motor at `duty` until now + timeout_us (obligatory) or stop().
  PulseResult start_continuous(float duty, std::uint32_t timeout_us, std::uint64_t now_us);
  /// Immediate stop: the PWM output is set to 0 inside this call.
  void stop(std::uint64_t now_us);
  /// While inhibited every start is refused with PulseResult::inhibited; setting it stops.
  void set_inhibited(bool inhibited, std::uint64_t now_us);

  /// Applies all edges due up to now_us and accounts the thermal budget. Call at least at
  /// next_edge_us(); calling more often is harmless. O(edges due).
  void update(std::uint64_t now_us);
  /// Time of the next edge, or UINT64_MAX when idle.
  [[nodiscard]] std::uint64_t next_edge_us() const;

  [[nodiscard]] bool active() const { return mode_ != Mode::idle; }
  [[nodiscard]] float duty() const { return output_duty_; }
  [[nodiscard]] const PulseLimits& limits() const { return limits_; }
  [[nodiscard]] bool limits_valid() const { return limits_valid_; }
  /// Motor cuts by the running thermal check (only increases).
  [[nodiscard]] std::uint32_t thermal_cutoffs() const { return thermal_cutoffs_; }
  /// Pulses whose on phase started since construction (only increases).
  [[nodiscard]] std::uint32_t pulses_started() const { return pulses_started_; }
  /// Energy (duty x us) in the current thermal window, for tests and telemetry.
  [[nodiscard]] float window_energy_duty_us() const;

 private:
  enum class Mode : std::uint8_t { idle, train, continuous };
  PulseResult check_duty(float duty) const;
  PulseResult check_thermal(float command_window_energy, std::uint64_t now_us);
  void set_output(float duty);
  void account(std::uint64_t now_us);

  PwmOutput& pwm_;
  PulseLimits limits_;
  bool limits_valid_ = true;
  Mode mode_ = Mode::idle;
  PulseTrain train_{};
  std::uint64_t start_us_ = 0;
  std::uint32_t pulse_index_ = 0;
  float pulse_duty_ = 0.0F;
  bool in_on_phase_ = false;
  std::uint64_t continuous_end_us_ = 0;
  float output_duty_ = 0.0F;
  bool inhibited_ = false;
  // Thermal window: energy per bucket, ring indexed by absolute bucket number.
  float buckets_[kMaxThermalBuckets] = {};
  int bucket_count_ = 50;
  std::uint64_t accounted_until_us_ = 0;
  std::uint32_t thermal_cutoffs_ = 0;
  std::uint32_t pulses_started_ = 0;
};

}  // namespace granular::firmware
