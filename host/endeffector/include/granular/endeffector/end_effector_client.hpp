#pragma once
// The host's client of the end-effector board (scale + vibration motor) over CAN.
//
//   SteadyClock clock;  auto bus = can::open_bus("udp:127.0.0.1:47000");
//   EndEffectorClient board(clock, *bus, 1);
//   board.connect();                       // identity + protocol version check, heartbeat on
//   board.tare();                          // waits for the Ack, returns a typed result
//   auto reading = board.wait_for_stable(5s);
//   board.set_actuators_enabled(true);
//   board.vibrate_tap({.duty_0_1 = 0.8, .tap_count = 5, .tap_on_ms = 4, .tap_period_ms = 80});
//
// Threading: single-threaded, like the Clock it is given: every call and the heartbeat
// activity run on the clock's owner thread. The heartbeat is a periodic Clock activity
// (every 50 ms), so it runs while the owner sleeps or waits, and stops if the owner hangs
// (which is what the board's failsafe must see). The heartbeat activity also drains the bus,
// so latest_telemetry() stays current while the owner waits on something else.
//
// Commands wait for their Ack (polling the bus, Clock::wait_for_activity between polls) up
// to a timeout and return a CommandResult; they never throw for a board's refusal or a
// timeout. They throw std::invalid_argument for parameters outside the protocol's ranges,
// naming the parameter and the range.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "granular/can/can_bus.hpp"
#include "granular/common/clock.hpp"
#include "granular/protocol/protocol.hpp"

namespace granular::endeffector {

enum class CommandStatus : std::uint8_t {
  ok,           ///< the board acknowledged with Result::ok
  rejected,     ///< the board acknowledged with another result (see board_result)
  timeout,      ///< no Ack (or no answer report) within the timeout
  send_failed,  ///< the bus refused the frame (bus-off, closed, queue full)
};
[[nodiscard]] const char* to_string(CommandStatus s);

struct CommandResult {
  CommandStatus status = CommandStatus::timeout;
  protocol::Result board_result = protocol::Result::ok;  ///< meaningful for ok / rejected
  std::int32_t detail = 0;  ///< the Ack's detail (calibrate point 2: gain, counts per gram)
  std::string message;      ///< human-readable: command, node, outcome
  [[nodiscard]] bool ok() const { return status == CommandStatus::ok; }
};

/// A command result with the value the command asked for (valid only when result.ok()).
template <typename T>
struct Reply {
  CommandResult result;
  T value{};
  [[nodiscard]] bool ok() const { return result.ok(); }
};

/// The oldest board firmware this host works with: 0.2.0 is the first that stores the pan's
/// dynamics and the calibration date over CAN (PanDynamicsSet, CalibrationDateSet) and
/// reports its calibration page (CalibrationInfo), which `granular scale calibrate|identify`
/// and the dispense's calibration check need.
inline constexpr std::uint8_t kMinimumFirmwareMajor = 0;
inline constexpr std::uint8_t kMinimumFirmwareMinor = 2;
inline constexpr std::uint8_t kMinimumFirmwarePatch = 0;

struct BoardIdentity {
  std::uint8_t firmware_major = 0, firmware_minor = 0, firmware_patch = 0;
  std::uint8_t protocol_major = 0, protocol_minor = 0;
  protocol::BoardKind board_kind = protocol::BoardKind::unknown;
  std::uint16_t board_serial = 0;
};

struct Telemetry {
  double mass_mg = 0.0;  ///< filtered net mass (1 ug resolution)
  bool stable = false;
  bool overload = false;
  bool adc_fault = false;
  bool tared = false;
  std::uint8_t sequence = 0;
  std::uint16_t board_time_ms = 0;  ///< board uptime mod 65536
  Nanoseconds received_at{0};       ///< host clock
};

struct SettledEstimate {
  double settled_mass_mg = 0.0;
  std::uint8_t confidence_pct = 0;
  bool valid = false;
  bool converged = false;
  std::uint16_t board_time_ms = 0;
  Nanoseconds received_at{0};
};

/// What the board's calibration page holds (CalibrationInfo).
struct CalibrationInfo {
  bool calibrated = false;
  std::uint16_t calibration_date_days = 0;  ///< days since 1970-01-01; 0: no date recorded
  double pan_natural_hz = 0.0;
  double pan_damping = 0.0;
};

struct BoardStatus {
  protocol::NodeState node_state = protocol::NodeState::boot;
  bool actuators_enabled = false;
  bool vibrating = false;
  bool calibrated = false;
  std::uint16_t active_faults = 0;  ///< protocol::fault_bit() mask
  std::uint32_t uptime_ms = 0;
  Nanoseconds received_at{0};
};

/// An emergency frame of the board.
struct FaultReport {
  protocol::ErrorCode code = protocol::ErrorCode::internal;
  protocol::NodeState node_state = protocol::NodeState::fault;
  std::uint16_t detail = 0;
  std::uint32_t board_uptime_ms = 0;
  Nanoseconds received_at{0};
  [[nodiscard]] std::string describe() const;
};

struct FaultCounters {
  std::uint16_t active_faults = 0;
  std::uint16_t latched_faults = 0;
  std::uint8_t heartbeat_timeouts = 0;
  std::uint8_t adc_faults = 0;
  std::uint8_t can_errors = 0;
};

struct FilterSettings {
  std::uint16_t window_samples = 100;     ///< 1..1000 ADC samples (1 kHz)
  double stable_band_mg = 0.5;            ///< 0.001..65.535 mg
  std::uint16_t stable_hold_ms = 200;     ///< 0..65535 ms
  std::uint8_t telemetry_period_ms = 10;  ///< 5..250 ms (protocol default 10 = 100 Hz)
};

struct PulseTrain {
  double duty_0_1 = 1.0;     ///< (0, 1], rounded to whole percent (>= 1 %)
  double on_time_ms = 1.0;   ///< 0.1..6553.5 ms, rounded to 0.1 ms
  double off_time_ms = 1.0;  ///< 0..6553.5 ms, rounded to 0.1 ms
  unsigned count = 1;        ///< 1..65535
};

struct TapPattern {
  double duty_0_1 = 1.0;         ///< duty of the first tap, (0, 1]
  unsigned tap_count = 1;        ///< 1..255
  double tap_on_ms = 5.0;        ///< 0.1..6553.5 ms, rounded to 0.1 ms
  unsigned tap_period_ms = 100;  ///< 1..65535, > tap_on_ms
  double decay_0_1 = 0.0;        ///< each tap's duty = previous * (1 - decay), [0, 1]
};

struct RawSampleBatch {
  std::uint32_t board_time_us = 0;  ///< of sample 0
  std::uint16_t interval_us = 0;
  std::vector<std::int32_t> counts;  ///< raw signed 24-bit ADC counts
};

struct ClientTimeouts {
  Nanoseconds ack{std::chrono::milliseconds(250)};  ///< protocol: 100 ms + transport margin
  Nanoseconds settling_ack{
      std::chrono::milliseconds(3500)};  ///< tare/zero/calibrate (protocol: 3 s)
  Nanoseconds board_lost{std::chrono::milliseconds(protocol::kBoardHeartbeatTimeoutMs)};
  Nanoseconds heartbeat_period{std::chrono::milliseconds(protocol::kHostHeartbeatPeriodMs)};
};

class EndEffectorClient {
 public:
  /// Talks to the board with `node_id` (0..15) on `bus`. Does not send anything yet.
  /// Throws std::invalid_argument for a node id above 15. `clock` and `bus` must outlive
  /// the client.
  EndEffectorClient(Clock& clock, can::CanBus& bus, std::uint8_t node_id,
                    ClientTimeouts timeouts = {});
  ~EndEffectorClient();
  EndEffectorClient(const EndEffectorClient&) = delete;
  EndEffectorClient& operator=(const EndEffectorClient&) = delete;

  /// Starts the heartbeat (actuators disabled), asks for the board's identity and checks
  /// its protocol and firmware versions. Throws granular::CellFault if the board does not
  /// answer (naming the bus and node), if its protocol major version differs from this
  /// host's (naming both versions), or if its firmware is older than kMinimumFirmware*
  /// (naming both versions and how to flash); the heartbeat keeps running unless the board
  /// is refused.
  BoardIdentity connect();
  [[nodiscard]] bool connected() const { return connected_; }
  [[nodiscard]] const std::optional<BoardIdentity>& identity() const { return identity_; }

  /// The heartbeat's actuators_enable flag: true lets the board run the vibration motor.
  /// Sends a heartbeat at once when the flag changes (if the heartbeat runs).
  void set_actuators_enabled(bool enabled);
  void set_host_state(protocol::HostState state);
  /// Starts / stops the periodic heartbeat (connect() starts it). Stopping it makes the
  /// board fail safe after kHostHeartbeatTimeoutMs (200 ms).
  void start_heartbeat();
  void stop_heartbeat();

  // ----- scale
  CommandResult tare();
  CommandResult zero();
  /// One point of the two-point calibration (point 1 or 2) with the known mass on the pan
  /// (0..1e6 mg). The Ack of point 2 carries the gain in result.detail.
  CommandResult calibrate_point(unsigned point, double reference_mass_mg);
  /// Stores the pan's identified dynamics (0.1..50 Hz, damping 0.02..0.95, rounded to
  /// 0.01 Hz and 0.001) in the board's calibration page.
  CommandResult set_pan_dynamics(double natural_hz, double damping);
  /// Records the day of the calibration (days since 1970-01-01, 1..65535).
  CommandResult set_calibration_date(unsigned days_since_1970);
  /// The board's calibration page: calibrated, date, pan dynamics.
  Reply<CalibrationInfo> calibration_info();
  Reply<FilterSettings> get_filter_config();
  /// Sets the filter; the value is the configuration the board reports in force.
  Reply<FilterSettings> set_filter_config(const FilterSettings& settings);
  /// Asks for `sample_count` (1..1024) raw samples and waits for the whole batch.
  Reply<RawSampleBatch> request_raw_samples(unsigned sample_count);

  // ----- vibration (needs set_actuators_enabled(true), else rejected: actuators_disabled)
  CommandResult vibrate_pulse_train(const PulseTrain& train);
  CommandResult vibrate_tap(const TapPattern& pattern);
  /// Continuous vibration; `timeout` (1 ms..60 s) is obligatory.
  CommandResult vibrate_continuous(double duty_0_1, Nanoseconds timeout);
  CommandResult stop_vibration();

  // ----- faults
  Reply<FaultCounters> fault_status();
  CommandResult clear_faults(std::uint16_t mask = protocol::kAllFaultBits);
  /// Emergency frames received since the last call, oldest first.
  std::vector<FaultReport> take_faults();

  // ----- state (each call first drains the bus)
  [[nodiscard]] std::optional<Telemetry> latest_telemetry();
  [[nodiscard]] std::optional<SettledEstimate> latest_settled();
  [[nodiscard]] std::optional<BoardStatus> board_status();
  /// True while board heartbeats arrive (the last within ClientTimeouts::board_lost).
  [[nodiscard]] bool board_alive();
  /// Telemetry frames missed, from gaps in their sequence counter.
  [[nodiscard]] std::uint64_t telemetry_frames_lost() const { return telemetry_lost_; }
  /// Frames of our node that failed to decode (counted, otherwise ignored).
  [[nodiscard]] std::uint64_t malformed_frames() const { return malformed_; }

  /// Waits (Clock::wait_for_activity) until a telemetry frame received after the call is
  /// stable; nullopt on timeout.
  std::optional<Telemetry> wait_for_stable(Nanoseconds timeout);
  /// Waits for the next telemetry frame received after the call; nullopt on timeout.
  std::optional<Telemetry> wait_for_telemetry(Nanoseconds timeout);

  /// Called for every telemetry frame, as it is received (may run inside the heartbeat
  /// activity). Replaces any earlier listener; pass {} to remove.
  void on_telemetry(std::function<void(const Telemetry&)> listener) {
    telemetry_listener_ = std::move(listener);
  }
  /// Called for every emergency frame as it is received.
  void on_fault(std::function<void(const FaultReport&)> listener) {
    fault_listener_ = std::move(listener);
  }

  /// Reads every waiting frame and updates the state. Called by every other function;
  /// call it yourself only in a loop that uses none of them.
  void poll();

 private:
  template <typename M>
  CommandResult command(const M& message, Nanoseconds timeout,
                        const std::function<bool()>& answered = nullptr);
  bool send_frame(const protocol::CanFrame& frame);
  void send_heartbeat(Nanoseconds now);
  void handle(const protocol::CanFrame& frame);
  std::uint8_t next_sequence() { return ++sequence_; }
  std::string who() const;

  Clock& clock_;
  can::CanBus& bus_;
  std::uint8_t node_id_;
  ClientTimeouts timeouts_;
  std::optional<Clock::ActivityId> heartbeat_;
  bool actuators_enable_ = false;
  protocol::HostState host_state_ = protocol::HostState::idle;
  bool connected_ = false;
  std::uint8_t sequence_ = 0;

  std::optional<BoardIdentity> identity_;
  std::optional<Telemetry> telemetry_;
  std::uint64_t telemetry_count_ = 0;
  std::uint64_t telemetry_lost_ = 0;
  std::uint64_t malformed_ = 0;
  std::optional<SettledEstimate> settled_;
  std::optional<BoardStatus> board_status_;
  std::vector<FaultReport> faults_;

  // Answers, keyed by sequence (the last of each kind).
  std::vector<protocol::Ack> acks_;  ///< acks not yet claimed, oldest first (bounded)
  std::optional<protocol::Identity> identity_reply_;
  std::optional<protocol::FilterConfig> filter_reply_;
  std::optional<protocol::FaultStatus> fault_reply_;
  std::optional<protocol::CalibrationInfo> calibration_reply_;
  std::optional<protocol::RawSamplesHeader> raw_header_;
  std::vector<std::int32_t> raw_counts_;
  std::vector<bool> raw_have_;
  std::size_t raw_received_ = 0;

  std::function<void(const Telemetry&)> telemetry_listener_;
  std::function<void(const FaultReport&)> fault_listener_;
};

}  // namespace granular::endeffector
