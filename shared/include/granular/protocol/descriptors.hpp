#pragma once
// THE definition of every message of the protocol: identifier (function code), direction,
// length, and each signal's bit position, width, signedness, raw range, scaling and unit.
// Encoding and decoding (codec.hpp), the typed structs' checks (messages.hpp), the protocol
// document's message table and the DBC (shared/tools) are all derived from this table.
//
// Conventions: all multi-byte signals are little-endian (Intel); bit positions count from
// bit 0 of data byte 0 (bit n is bit n%8 of byte n/8), as DBC `@1` does. Physical value =
// raw * factor + offset. Bits not covered by a signal are sent as 0 and ignored on receipt.
// Freestanding: constexpr data only, no heap.
#include <cstddef>
#include <cstdint>

#include "granular/protocol/constants.hpp"
#include "granular/protocol/enums.hpp"
#include "granular/protocol/result.hpp"

namespace granular::protocol {

/// One named value of an enumerated signal (for the DBC's VAL_ and the document).
struct ValueName {
  std::int64_t value;
  const char* name;
};

struct SignalDescriptor {
  const char* name;         ///< snake_case, unique within the message
  std::uint8_t start_bit;   ///< little-endian bit position of the least significant bit
  std::uint8_t bit_length;  ///< 1..32
  bool is_signed;           ///< two's complement
  std::int64_t min_raw;     ///< smallest valid raw value (decode rejects below)
  std::int64_t max_raw;     ///< largest valid raw value (decode rejects above)
  double factor;            ///< physical = raw * factor + offset (documentation, DBC)
  double offset;
  const char* unit;                   ///< of the physical value, "" if none
  const char* comment;                ///< one sentence
  const ValueName* values = nullptr;  ///< named values of an enumerated signal, or null
  std::uint8_t value_count = 0;
};

enum class Direction : std::uint8_t { host_to_board, board_to_host };

/// Every message of the protocol. The order is the order of kMessages.
enum class MessageKind : std::uint8_t {
  emergency,
  vibrate_stop,
  host_heartbeat,
  board_heartbeat,
  ack,
  scale_telemetry,
  scale_settled,
  raw_samples_header,
  raw_samples_data,
  identity,
  filter_config,
  fault_status,
  tare,
  zero,
  calibrate,
  vibrate_pulse_train,
  vibrate_tap,
  vibrate_continuous,
  filter_config_set,
  filter_config_get,
  raw_samples_request,
  identity_request,
  fault_status_request,
  clear_faults,
  calibration_info,
  pan_dynamics_set,
  calibration_date_set,
  calibration_info_request,
};
inline constexpr std::size_t kMessageCount = 28;

struct MessageDescriptor {
  MessageKind kind;
  const char* name;            ///< CamelCase, the DBC message name
  std::uint8_t function_code;  ///< id = function_code << kNodeIdBits | node_id
  Direction direction;
  bool is_command;      ///< host command: first signal is `sequence`, answered by an Ack
  std::uint8_t length;  ///< exact data length (DLC)
  const SignalDescriptor* signals;
  std::uint8_t signal_count;
  const char* comment;
};

namespace detail {
// ----- value tables of enumerated signals
inline constexpr ValueName kNodeStateValues[] = {
    {0, "boot"}, {1, "standby"}, {2, "operational"}, {3, "failsafe"}, {4, "fault"}};
inline constexpr ValueName kHostStateValues[] = {{0, "idle"}, {1, "active"}, {2, "stopping"}};
inline constexpr ValueName kErrorCodeValues[] = {
    {1, "heartbeat_lost"}, {2, "adc_fault"},           {3, "scale_overload"},
    {4, "motor_fault"},    {5, "can_bus_off"},         {6, "can_overrun"},
    {7, "watchdog_reset"}, {8, "calibration_invalid"}, {9, "internal"}};
inline constexpr ValueName kResultValues[] = {{0, "ok"},
                                              {1, "unknown_id"},
                                              {2, "wrong_length"},
                                              {3, "out_of_range"},
                                              {4, "busy"},
                                              {5, "actuators_disabled"},
                                              {6, "not_stable"},
                                              {7, "invalid_state"},
                                              {8, "calibration_invalid"},
                                              {9, "internal_error"}};
inline constexpr ValueName kBoardKindValues[] = {
    {0, "unknown"}, {1, "simulated"}, {2, "stm32g474"}, {3, "qemu"}};

template <std::size_t N>
constexpr std::uint8_t count_of(const ValueName (&)[N]) {
  return static_cast<std::uint8_t>(N);
}

// ----- signal builders
constexpr SignalDescriptor u(const char* name, std::uint8_t start, std::uint8_t len,
                             std::int64_t min_raw, std::int64_t max_raw, double factor,
                             const char* unit, const char* comment) {
  return {name, start, len, false, min_raw, max_raw, factor, 0.0, unit, comment};
}
constexpr SignalDescriptor s(const char* name, std::uint8_t start, std::uint8_t len,
                             std::int64_t min_raw, std::int64_t max_raw, double factor,
                             const char* unit, const char* comment) {
  return {name, start, len, true, min_raw, max_raw, factor, 0.0, unit, comment};
}
constexpr SignalDescriptor flag(const char* name, std::uint8_t bit, const char* comment) {
  return {name, bit, 1, false, 0, 1, 1.0, 0.0, "", comment};
}
template <std::size_t N>
constexpr SignalDescriptor e(const char* name, std::uint8_t start, std::uint8_t len,
                             std::int64_t min_raw, std::int64_t max_raw,
                             const ValueName (&values)[N], const char* comment) {
  return {name, start, len, false,   min_raw, max_raw,
          1.0,  0.0,   "",  comment, values,  static_cast<std::uint8_t>(N)};
}
constexpr SignalDescriptor sequence() {
  return u("sequence", 0, 8, 0, 255, 1.0, "",
           "chosen by the host, echoed in the Ack (and in a report answering the command)");
}
constexpr std::int64_t kU16 = 0xFFFF;
constexpr std::int64_t kU32 = 0xFFFFFFFF;
constexpr std::int64_t kI32Min = -2147483648LL;
constexpr std::int64_t kI32Max = 2147483647LL;

// ----- board -> host
inline constexpr SignalDescriptor kEmergency[] = {
    e("error_code", 0, 8, 1, kMaxErrorCode, kErrorCodeValues, "what went wrong"),
    e("node_state", 8, 8, 0, kMaxNodeState, kNodeStateValues, "board state after the error"),
    u("detail", 16, 16, 0, kU16, 1.0, "", "error-specific detail (e.g. ADC status register)"),
    u("uptime_ms", 32, 32, 0, kU32, 1.0, "ms", "board uptime when the error occurred"),
};
inline constexpr SignalDescriptor kBoardHeartbeat[] = {
    e("node_state", 0, 8, 0, kMaxNodeState, kNodeStateValues, "board state"),
    flag("actuators_enabled", 8, "1 while the vibration motor may run"),
    flag("vibrating", 9, "1 while a vibration command runs"),
    flag("calibrated", 10, "1 when a valid two-point calibration is in use"),
    u("active_faults", 16, 16, 0, kAllFaultBits, 1.0, "",
      "bit (c-1) set while error code c is active"),
    u("uptime_ms", 32, 32, 0, kU32, 1.0, "ms", "time since board reset (wraps after 49.7 days)"),
};
inline constexpr SignalDescriptor kAck[] = {
    u("command", 0, 8, 0, kMaxFunctionCode, 1.0, "", "function code of the acknowledged command"),
    u("sequence", 8, 8, 0, 255, 1.0, "", "the command's sequence"),
    e("result", 16, 8, 0, kMaxResult, kResultValues, "outcome of the command"),
    s("detail", 32, 32, kI32Min, kI32Max, 1.0, "",
      "command-specific: calibrate point 2 -> gain in counts per gram; else 0"),
};
inline constexpr SignalDescriptor kScaleTelemetry[] = {
    s("mass_ug", 0, 32, kI32Min, kI32Max, 0.001, "mg", "filtered net mass (1 ug per bit)"),
    flag("stable", 32, "1 when the reading meets the stability criterion of the filter config"),
    flag("overload", 33, "1 when the raw reading is outside the load cell's range"),
    flag("adc_fault", 34, "1 when the ADC is not delivering samples"),
    flag("tared", 35, "1 when a tare offset is applied (net mass)"),
    u("sequence", 40, 8, 0, 255, 1.0, "", "telemetry frame counter, +1 per frame, wraps"),
    u("timestamp_ms", 48, 16, 0, kU16, 1.0, "ms", "board uptime of the newest sample, mod 65536"),
};
inline constexpr SignalDescriptor kScaleSettled[] = {
    s("settled_mass_ug", 0, 32, kI32Min, kI32Max, 0.001, "mg",
      "the firmware's estimate of the value the reading will settle at"),
    u("confidence_pct", 32, 8, 0, 100, 1.0, "%", "confidence in the estimate"),
    flag("valid", 40, "1 when an estimate exists (else settled_mass_ug is 0)"),
    flag("converged", 41, "1 when the estimate meets the firmware's convergence criterion"),
    u("timestamp_ms", 48, 16, 0, kU16, 1.0, "ms", "board uptime of the estimate, mod 65536"),
};
inline constexpr SignalDescriptor kRawSamplesHeader[] = {
    u("timestamp_us", 0, 32, 0, kU32, 1.0, "us", "board time of sample 0, mod 2^32"),
    u("sample_count", 32, 16, 1, kMaxRawSamples, 1.0, "", "samples in the batch"),
    u("interval_us", 48, 16, 1, kU16, 1.0, "us", "time between consecutive samples"),
};
inline constexpr SignalDescriptor kRawSamplesData[] = {
    u("index", 0, 16, 0, kMaxRawSamples - 1, 1.0, "", "batch index of sample_a"),
    s("sample_a", 16, 24, -8388608, 8388607, 1.0, "counts", "raw ADC counts of sample index"),
    s("sample_b", 40, 24, -8388608, 8388607, 1.0, "counts",
      "raw ADC counts of sample index+1 (0 past the end of the batch)"),
};
inline constexpr SignalDescriptor kIdentity[] = {
    sequence(),
    u("firmware_major", 8, 8, 0, 255, 1.0, "", "firmware version major"),
    u("firmware_minor", 16, 8, 0, 255, 1.0, "", "firmware version minor"),
    u("firmware_patch", 24, 8, 0, 255, 1.0, "", "firmware version patch"),
    u("protocol_major", 32, 8, 0, 255, 1.0, "", "protocol version major the board speaks"),
    u("protocol_minor", 40, 8, 0, 255, 1.0, "", "protocol version minor the board speaks"),
    e("board_kind", 48, 4, 0, kMaxBoardKind, kBoardKindValues, "kind of board"),
    u("board_serial", 52, 12, 0, 4095, 1.0, "", "serial number of the board"),
};
inline constexpr SignalDescriptor kFilterConfigSignals[] = {
    sequence(),
    u("window_samples", 8, 16, 1, kMaxFilterWindowSamples, 1.0, "",
      "moving window of the filter and the stability test, in ADC samples (1 kHz)"),
    u("stable_band_ug", 24, 16, 1, kU16, 0.001, "mg",
      "stable when max - min of the filtered mass over the window is within this band"),
    u("stable_hold_ms", 40, 16, 0, kU16, 1.0, "ms", "and has been for at least this long"),
    u("telemetry_period_ms", 56, 8, kMinTelemetryPeriodMs, kMaxTelemetryPeriodMs, 1.0, "ms",
      "period of ScaleTelemetry and ScaleSettled"),
};
inline constexpr SignalDescriptor kFaultStatus[] = {
    sequence(),
    u("active_faults", 8, 16, 0, kAllFaultBits, 1.0, "",
      "bit (c-1) set while error code c is active"),
    u("latched_faults", 24, 16, 0, kAllFaultBits, 1.0, "",
      "bit (c-1) set once error code c occurred, until clear_faults"),
    u("heartbeat_timeouts", 40, 8, 0, 255, 1.0, "",
      "host heartbeat losses since reset (saturates)"),
    u("adc_faults", 48, 8, 0, 255, 1.0, "", "ADC faults since reset (saturates)"),
    u("can_errors", 56, 8, 0, 255, 1.0, "", "CAN error passive / bus-off events (saturates)"),
};

// ----- host -> board
inline constexpr SignalDescriptor kHostHeartbeat[] = {
    e("host_state", 0, 8, 0, kMaxHostState, kHostStateValues, "host state"),
    flag("actuators_enable", 8, "1 allows the board's actuators to run; 0 stops them at once"),
    u("error_flags", 16, 16, 0, kU16, 1.0, "", "host-side error flags (informational)"),
    u("uptime_ms", 32, 32, 0, kU32, 1.0, "ms", "host uptime"),
};
inline constexpr SignalDescriptor kSequenceOnly[] = {sequence()};
inline constexpr SignalDescriptor kCalibrate[] = {
    sequence(),
    u("point", 8, 8, 1, 2, 1.0, "", "1: first point (usually the empty pan), 2: second point"),
    s("reference_mass_ug", 16, 32, 0, kMaxReferenceMass_ug, 0.001, "mg",
      "the known mass on the pan for this point"),
};
inline constexpr SignalDescriptor kVibratePulseTrain[] = {
    sequence(),
    u("duty_pct", 8, 8, 1, 100, 1.0, "%", "PWM duty (amplitude) during on time"),
    u("on_time_100us", 16, 16, 1, kU16, 0.1, "ms", "on time of each pulse (0.1 ms per bit)"),
    u("off_time_100us", 32, 16, 0, kU16, 0.1, "ms", "off time after each pulse (0.1 ms per bit)"),
    u("count", 48, 16, 1, kU16, 1.0, "", "number of pulses"),
};
inline constexpr SignalDescriptor kVibrateTap[] = {
    sequence(),
    u("duty_pct", 8, 8, 1, 100, 1.0, "%", "PWM duty of the first tap"),
    u("tap_count", 16, 8, 1, 255, 1.0, "", "number of taps"),
    u("tap_on_100us", 24, 16, 1, kU16, 0.1, "ms", "motor on time of one tap (0.1 ms per bit)"),
    u("tap_period_ms", 40, 16, 1, kU16, 1.0, "ms",
      "start-to-start time of taps; must exceed the on time (else Ack out_of_range)"),
    u("decay_pct", 56, 8, 0, 100, 1.0, "%",
      "each tap's duty is the previous one's reduced by this percentage"),
};
inline constexpr SignalDescriptor kVibrateContinuous[] = {
    sequence(),
    u("duty_pct", 8, 8, 1, 100, 1.0, "%", "PWM duty"),
    u("timeout_ms", 16, 16, 1, kMaxContinuousTimeoutMs, 1.0, "ms",
      "obligatory: the motor stops after this time unless a new command replaces it"),
};
inline constexpr SignalDescriptor kRawSamplesRequest[] = {
    sequence(),
    u("sample_count", 8, 16, 1, kMaxRawSamples, 1.0, "", "number of consecutive ADC samples"),
};
inline constexpr SignalDescriptor kClearFaults[] = {
    sequence(),
    u("mask", 8, 16, 1, kAllFaultBits, 1.0, "", "latched fault bits to clear"),
};
inline constexpr SignalDescriptor kCalibrationInfo[] = {
    sequence(),
    flag("calibrated", 8, "1 when a valid two-point calibration is in use"),
    u("calibration_date_days", 16, 16, 0, kU16, 1.0, "d",
      "day of the last calibration, days since 1970-01-01 (0: no date recorded)"),
    u("pan_natural_centihz", 32, 16, kMinPanNaturalCentiHz, kMaxPanNaturalCentiHz, 0.01, "Hz",
      "the pan's natural frequency the settled-value estimator uses"),
    u("pan_damping_permille", 48, 16, kMinPanDampingPermille, kMaxPanDampingPermille, 0.001, "",
      "the pan's damping ratio the settled-value estimator uses"),
};
inline constexpr SignalDescriptor kPanDynamicsSet[] = {
    sequence(),
    u("pan_natural_centihz", 8, 16, kMinPanNaturalCentiHz, kMaxPanNaturalCentiHz, 0.01, "Hz",
      "the pan's identified natural frequency"),
    u("pan_damping_permille", 24, 16, kMinPanDampingPermille, kMaxPanDampingPermille, 0.001, "",
      "the pan's identified damping ratio (underdamped)"),
};
inline constexpr SignalDescriptor kCalibrationDateSet[] = {
    sequence(),
    u("calibration_date_days", 8, 16, 1, kU16, 1.0, "d",
      "day of the calibration just made, days since 1970-01-01"),
};

template <std::size_t N>
constexpr std::uint8_t n(const SignalDescriptor (&)[N]) {
  return static_cast<std::uint8_t>(N);
}

constexpr Direction kToHost = Direction::board_to_host;
constexpr Direction kToBoard = Direction::host_to_board;
}  // namespace detail

/// The message table, indexed by MessageKind. Function codes: a lower code wins arbitration.
inline constexpr MessageDescriptor kMessages[kMessageCount] = {
    {MessageKind::emergency, "Emergency", 0x01, detail::kToHost, false, 8, detail::kEmergency,
     detail::n(detail::kEmergency), "sent once when an error occurs; highest priority"},
    {MessageKind::vibrate_stop, "VibrateStop", 0x02, detail::kToBoard, true, 1,
     detail::kSequenceOnly, 1, "stop any vibration at once"},
    {MessageKind::host_heartbeat, "HostHeartbeat", 0x03, detail::kToBoard, false, 8,
     detail::kHostHeartbeat, detail::n(detail::kHostHeartbeat),
     "every 50 ms; keeps the board's actuators enabled (failsafe after 200 ms without)"},
    {MessageKind::board_heartbeat, "BoardHeartbeat", 0x04, detail::kToHost, false, 8,
     detail::kBoardHeartbeat, detail::n(detail::kBoardHeartbeat), "every 100 ms"},
    {MessageKind::ack, "Ack", 0x05, detail::kToHost, false, 8, detail::kAck,
     detail::n(detail::kAck), "answers every command, after any report the command asks for"},
    {MessageKind::scale_telemetry, "ScaleTelemetry", 0x08, detail::kToHost, false, 8,
     detail::kScaleTelemetry, detail::n(detail::kScaleTelemetry),
     "every telemetry_period_ms (default 10 ms): the filtered reading"},
    {MessageKind::scale_settled, "ScaleSettled", 0x09, detail::kToHost, false, 8,
     detail::kScaleSettled, detail::n(detail::kScaleSettled),
     "every telemetry_period_ms, after ScaleTelemetry: the settled-value estimate"},
    {MessageKind::raw_samples_header, "RawSamplesHeader", 0x0A, detail::kToHost, false, 8,
     detail::kRawSamplesHeader, detail::n(detail::kRawSamplesHeader),
     "starts a batch answering RawSamplesRequest"},
    {MessageKind::raw_samples_data, "RawSamplesData", 0x0B, detail::kToHost, false, 8,
     detail::kRawSamplesData, detail::n(detail::kRawSamplesData),
     "two samples of the batch; ceil(sample_count / 2) frames follow the header"},
    {MessageKind::identity, "Identity", 0x0C, detail::kToHost, false, 8, detail::kIdentity,
     detail::n(detail::kIdentity), "answers IdentityRequest"},
    {MessageKind::filter_config, "FilterConfig", 0x0D, detail::kToHost, false, 8,
     detail::kFilterConfigSignals, detail::n(detail::kFilterConfigSignals),
     "the configuration in force; answers FilterConfigGet and FilterConfigSet"},
    {MessageKind::fault_status, "FaultStatus", 0x0E, detail::kToHost, false, 8,
     detail::kFaultStatus, detail::n(detail::kFaultStatus), "answers FaultStatusRequest"},
    {MessageKind::tare, "Tare", 0x10, detail::kToBoard, true, 1, detail::kSequenceOnly, 1,
     "tare: the present stable reading becomes the tare offset (net mass 0); ack when done"},
    {MessageKind::zero, "Zero", 0x11, detail::kToBoard, true, 1, detail::kSequenceOnly, 1,
     "zero: the present stable reading becomes the empty-pan zero; clears the tare"},
    {MessageKind::calibrate, "Calibrate", 0x12, detail::kToBoard, true, 6, detail::kCalibrate,
     detail::n(detail::kCalibrate), "two-point calibration, one point per command"},
    {MessageKind::vibrate_pulse_train, "VibratePulseTrain", 0x13, detail::kToBoard, true, 8,
     detail::kVibratePulseTrain, detail::n(detail::kVibratePulseTrain),
     "count pulses of on_time at duty, off_time apart; replaces any running vibration"},
    {MessageKind::vibrate_tap, "VibrateTap", 0x14, detail::kToBoard, true, 8, detail::kVibrateTap,
     detail::n(detail::kVibrateTap), "finger-tap pattern: short strong taps of decaying duty"},
    {MessageKind::vibrate_continuous, "VibrateContinuous", 0x15, detail::kToBoard, true, 4,
     detail::kVibrateContinuous, detail::n(detail::kVibrateContinuous),
     "continuous vibration with an obligatory timeout"},
    {MessageKind::filter_config_set, "FilterConfigSet", 0x16, detail::kToBoard, true, 8,
     detail::kFilterConfigSignals, detail::n(detail::kFilterConfigSignals),
     "set the filter; the board answers FilterConfig then Ack"},
    {MessageKind::filter_config_get, "FilterConfigGet", 0x17, detail::kToBoard, true, 1,
     detail::kSequenceOnly, 1, "the board answers FilterConfig then Ack"},
    {MessageKind::raw_samples_request, "RawSamplesRequest", 0x18, detail::kToBoard, true, 3,
     detail::kRawSamplesRequest, detail::n(detail::kRawSamplesRequest),
     "the board acks, then sends RawSamplesHeader and RawSamplesData frames"},
    {MessageKind::identity_request, "IdentityRequest", 0x19, detail::kToBoard, true, 1,
     detail::kSequenceOnly, 1, "the board answers Identity then Ack"},
    {MessageKind::fault_status_request, "FaultStatusRequest", 0x1A, detail::kToBoard, true, 1,
     detail::kSequenceOnly, 1, "the board answers FaultStatus then Ack"},
    {MessageKind::clear_faults, "ClearFaults", 0x1B, detail::kToBoard, true, 3,
     detail::kClearFaults, detail::n(detail::kClearFaults),
     "clear latched faults whose cause has gone; a fault still present stays latched"},
    {MessageKind::calibration_info, "CalibrationInfo", 0x0F, detail::kToHost, false, 8,
     detail::kCalibrationInfo, detail::n(detail::kCalibrationInfo),
     "answers CalibrationInfoRequest: what the calibration page holds"},
    {MessageKind::pan_dynamics_set, "PanDynamicsSet", 0x1C, detail::kToBoard, true, 5,
     detail::kPanDynamicsSet, detail::n(detail::kPanDynamicsSet),
     "store the pan's identified dynamics in the calibration page (the settled-value "
     "estimator restarts with them)"},
    {MessageKind::calibration_date_set, "CalibrationDateSet", 0x1D, detail::kToBoard, true, 3,
     detail::kCalibrationDateSet, detail::n(detail::kCalibrationDateSet),
     "store the date of the calibration in the calibration page"},
    {MessageKind::calibration_info_request, "CalibrationInfoRequest", 0x1E, detail::kToBoard, true,
     1, detail::kSequenceOnly, 1, "the board answers CalibrationInfo then Ack"},
};

/// The descriptor of a message kind. O(1).
[[nodiscard]] constexpr const MessageDescriptor& descriptor(MessageKind kind) {
  return kMessages[static_cast<std::size_t>(kind)];
}

// ----- compile-time checks of the whole table
namespace detail {
constexpr bool table_is_consistent() {
  for (std::size_t i = 0; i < kMessageCount; ++i) {
    const MessageDescriptor& m = kMessages[i];
    if (static_cast<std::size_t>(m.kind) != i) return false;  // indexed by kind
    if (m.function_code == 0 || m.function_code > kMaxFunctionCode) return false;
    if (m.length > 8 || m.signal_count == 0) return false;
    for (std::size_t j = 0; j < i; ++j)  // unique codes
      if (kMessages[j].function_code == m.function_code) return false;
    std::uint64_t used = 0;
    for (std::size_t k = 0; k < m.signal_count; ++k) {
      const SignalDescriptor& sg = m.signals[k];
      if (sg.bit_length == 0 || sg.bit_length > 32) return false;
      if (sg.start_bit + sg.bit_length > m.length * 8) return false;  // inside the frame
      const std::uint64_t bits = ((std::uint64_t{1} << sg.bit_length) - 1U) << sg.start_bit;
      if ((used & bits) != 0) return false;  // no overlap
      used |= bits;
      const std::int64_t lo = sg.is_signed ? -(std::int64_t{1} << (sg.bit_length - 1)) : 0;
      const std::int64_t hi = sg.is_signed ? (std::int64_t{1} << (sg.bit_length - 1)) - 1
                                           : (std::int64_t{1} << sg.bit_length) - 1;
      if (sg.min_raw < lo || sg.max_raw > hi || sg.min_raw > sg.max_raw) return false;
    }
    if (m.is_command) {  // commands start with the 8-bit sequence
      const SignalDescriptor& first = m.signals[0];
      if (first.start_bit != 0 || first.bit_length != 8 || first.is_signed) return false;
      if (m.direction != Direction::host_to_board) return false;
    }
  }
  return true;
}
static_assert(table_is_consistent(),
              "message table: kind order, unique function codes, signals within the frame, "
              "no overlaps, ranges representable, commands start with sequence");
}  // namespace detail

}  // namespace granular::protocol
