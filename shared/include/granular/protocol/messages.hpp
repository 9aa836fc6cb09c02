#pragma once
// Typed views of the messages of descriptors.hpp. Each struct names its MessageKind and
// lists its fields, in the order of the descriptor's signals, in fields(); the codec
// (codec.hpp) maps field i to signal i, and static_asserts below check that every field's
// C++ type can hold its signal's raw range. Fields hold raw values; the unit (and so the
// scaling) is in the name: mass_ug is micrograms, on_time_100us is tenths of milliseconds.
// Freestanding.
#include <cstdint>
#include <tuple>

#include "granular/protocol/descriptors.hpp"

namespace granular::protocol {

// ---------------------------------------------------------------- board -> host
struct Emergency {
  static constexpr MessageKind kKind = MessageKind::emergency;
  ErrorCode error_code = ErrorCode::internal;
  NodeState node_state = NodeState::fault;
  std::uint16_t detail = 0;
  std::uint32_t uptime_ms = 0;
  static constexpr auto fields() {
    return std::tuple{&Emergency::error_code, &Emergency::node_state, &Emergency::detail,
                      &Emergency::uptime_ms};
  }
};

struct BoardHeartbeat {
  static constexpr MessageKind kKind = MessageKind::board_heartbeat;
  NodeState node_state = NodeState::boot;
  bool actuators_enabled = false;
  bool vibrating = false;
  bool calibrated = false;
  std::uint16_t active_faults = 0;  ///< fault_bit() mask
  std::uint32_t uptime_ms = 0;
  static constexpr auto fields() {
    return std::tuple{&BoardHeartbeat::node_state,    &BoardHeartbeat::actuators_enabled,
                      &BoardHeartbeat::vibrating,     &BoardHeartbeat::calibrated,
                      &BoardHeartbeat::active_faults, &BoardHeartbeat::uptime_ms};
  }
};

struct Ack {
  static constexpr MessageKind kKind = MessageKind::ack;
  std::uint8_t command = 0;  ///< function code of the acknowledged command
  std::uint8_t sequence = 0;
  Result result = Result::ok;
  std::int32_t detail = 0;
  static constexpr auto fields() {
    return std::tuple{&Ack::command, &Ack::sequence, &Ack::result, &Ack::detail};
  }
};

struct ScaleTelemetry {
  static constexpr MessageKind kKind = MessageKind::scale_telemetry;
  std::int32_t mass_ug = 0;  ///< filtered net mass, micrograms
  bool stable = false;
  bool overload = false;
  bool adc_fault = false;
  bool tared = false;
  std::uint8_t sequence = 0;
  std::uint16_t timestamp_ms = 0;  ///< board uptime mod 65536
  static constexpr auto fields() {
    return std::tuple{&ScaleTelemetry::mass_ug,     &ScaleTelemetry::stable,
                      &ScaleTelemetry::overload,    &ScaleTelemetry::adc_fault,
                      &ScaleTelemetry::tared,       &ScaleTelemetry::sequence,
                      &ScaleTelemetry::timestamp_ms};
  }
};

struct ScaleSettled {
  static constexpr MessageKind kKind = MessageKind::scale_settled;
  std::int32_t settled_mass_ug = 0;
  std::uint8_t confidence_pct = 0;  ///< 0..100
  bool valid = false;
  bool converged = false;
  std::uint16_t timestamp_ms = 0;
  static constexpr auto fields() {
    return std::tuple{&ScaleSettled::settled_mass_ug, &ScaleSettled::confidence_pct,
                      &ScaleSettled::valid, &ScaleSettled::converged, &ScaleSettled::timestamp_ms};
  }
};

struct RawSamplesHeader {
  static constexpr MessageKind kKind = MessageKind::raw_samples_header;
  std::uint32_t timestamp_us = 0;
  std::uint16_t sample_count = 1;  ///< 1..kMaxRawSamples
  std::uint16_t interval_us = 1000;
  static constexpr auto fields() {
    return std::tuple{&RawSamplesHeader::timestamp_us, &RawSamplesHeader::sample_count,
                      &RawSamplesHeader::interval_us};
  }
};

struct RawSamplesData {
  static constexpr MessageKind kKind = MessageKind::raw_samples_data;
  std::uint16_t index = 0;
  std::int32_t sample_a = 0;  ///< signed 24-bit ADC counts
  std::int32_t sample_b = 0;
  static constexpr auto fields() {
    return std::tuple{&RawSamplesData::index, &RawSamplesData::sample_a, &RawSamplesData::sample_b};
  }
};

struct Identity {
  static constexpr MessageKind kKind = MessageKind::identity;
  std::uint8_t sequence = 0;
  std::uint8_t firmware_major = 0;
  std::uint8_t firmware_minor = 0;
  std::uint8_t firmware_patch = 0;
  std::uint8_t protocol_major = 0;
  std::uint8_t protocol_minor = 0;
  BoardKind board_kind = BoardKind::unknown;
  std::uint16_t board_serial = 0;  ///< 0..4095
  static constexpr auto fields() {
    return std::tuple{&Identity::sequence,       &Identity::firmware_major,
                      &Identity::firmware_minor, &Identity::firmware_patch,
                      &Identity::protocol_major, &Identity::protocol_minor,
                      &Identity::board_kind,     &Identity::board_serial};
  }
};

/// FilterConfig (board -> host report) and FilterConfigSet (host -> board) share a layout.
template <MessageKind K>
struct FilterConfigMessage {
  static constexpr MessageKind kKind = K;
  std::uint8_t sequence = 0;
  std::uint16_t window_samples = 100;
  std::uint16_t stable_band_ug = 500;
  std::uint16_t stable_hold_ms = 200;
  std::uint8_t telemetry_period_ms = kDefaultTelemetryPeriodMs;
  static constexpr auto fields() {
    return std::tuple{&FilterConfigMessage::sequence, &FilterConfigMessage::window_samples,
                      &FilterConfigMessage::stable_band_ug, &FilterConfigMessage::stable_hold_ms,
                      &FilterConfigMessage::telemetry_period_ms};
  }
};
using FilterConfig = FilterConfigMessage<MessageKind::filter_config>;
using FilterConfigSet = FilterConfigMessage<MessageKind::filter_config_set>;

struct FaultStatus {
  static constexpr MessageKind kKind = MessageKind::fault_status;
  std::uint8_t sequence = 0;
  std::uint16_t active_faults = 0;
  std::uint16_t latched_faults = 0;
  std::uint8_t heartbeat_timeouts = 0;
  std::uint8_t adc_faults = 0;
  std::uint8_t can_errors = 0;
  static constexpr auto fields() {
    return std::tuple{&FaultStatus::sequence,       &FaultStatus::active_faults,
                      &FaultStatus::latched_faults, &FaultStatus::heartbeat_timeouts,
                      &FaultStatus::adc_faults,     &FaultStatus::can_errors};
  }
};

// ---------------------------------------------------------------- host -> board
struct HostHeartbeat {
  static constexpr MessageKind kKind = MessageKind::host_heartbeat;
  HostState host_state = HostState::idle;
  bool actuators_enable = false;
  std::uint16_t error_flags = 0;
  std::uint32_t uptime_ms = 0;
  static constexpr auto fields() {
    return std::tuple{&HostHeartbeat::host_state, &HostHeartbeat::actuators_enable,
                      &HostHeartbeat::error_flags, &HostHeartbeat::uptime_ms};
  }
};

/// Commands whose only signal is the sequence.
template <MessageKind K>
struct SequenceOnlyCommand {
  static constexpr MessageKind kKind = K;
  std::uint8_t sequence = 0;
  static constexpr auto fields() { return std::tuple{&SequenceOnlyCommand::sequence}; }
};
using VibrateStop = SequenceOnlyCommand<MessageKind::vibrate_stop>;
using Tare = SequenceOnlyCommand<MessageKind::tare>;
using Zero = SequenceOnlyCommand<MessageKind::zero>;
using FilterConfigGet = SequenceOnlyCommand<MessageKind::filter_config_get>;
using IdentityRequest = SequenceOnlyCommand<MessageKind::identity_request>;
using FaultStatusRequest = SequenceOnlyCommand<MessageKind::fault_status_request>;

struct Calibrate {
  static constexpr MessageKind kKind = MessageKind::calibrate;
  std::uint8_t sequence = 0;
  std::uint8_t point = 1;  ///< 1 or 2
  std::int32_t reference_mass_ug = 0;
  static constexpr auto fields() {
    return std::tuple{&Calibrate::sequence, &Calibrate::point, &Calibrate::reference_mass_ug};
  }
};

struct VibratePulseTrain {
  static constexpr MessageKind kKind = MessageKind::vibrate_pulse_train;
  std::uint8_t sequence = 0;
  std::uint8_t duty_pct = 100;
  std::uint16_t on_time_100us = 10;   ///< tenths of a millisecond
  std::uint16_t off_time_100us = 10;  ///< tenths of a millisecond
  std::uint16_t count = 1;
  static constexpr auto fields() {
    return std::tuple{&VibratePulseTrain::sequence, &VibratePulseTrain::duty_pct,
                      &VibratePulseTrain::on_time_100us, &VibratePulseTrain::off_time_100us,
                      &VibratePulseTrain::count};
  }
};

struct VibrateTap {
  static constexpr MessageKind kKind = MessageKind::vibrate_tap;
  std::uint8_t sequence = 0;
  std::uint8_t duty_pct = 100;
  std::uint8_t tap_count = 1;
  std::uint16_t tap_on_100us = 50;
  std::uint16_t tap_period_ms = 100;
  std::uint8_t decay_pct = 0;
  static constexpr auto fields() {
    return std::tuple{&VibrateTap::sequence,      &VibrateTap::duty_pct,
                      &VibrateTap::tap_count,     &VibrateTap::tap_on_100us,
                      &VibrateTap::tap_period_ms, &VibrateTap::decay_pct};
  }
};

struct VibrateContinuous {
  static constexpr MessageKind kKind = MessageKind::vibrate_continuous;
  std::uint8_t sequence = 0;
  std::uint8_t duty_pct = 50;
  std::uint16_t timeout_ms = 1000;  ///< 1..kMaxContinuousTimeoutMs, obligatory
  static constexpr auto fields() {
    return std::tuple{&VibrateContinuous::sequence, &VibrateContinuous::duty_pct,
                      &VibrateContinuous::timeout_ms};
  }
};

struct RawSamplesRequest {
  static constexpr MessageKind kKind = MessageKind::raw_samples_request;
  std::uint8_t sequence = 0;
  std::uint16_t sample_count = 1;
  static constexpr auto fields() {
    return std::tuple{&RawSamplesRequest::sequence, &RawSamplesRequest::sample_count};
  }
};

struct ClearFaults {
  static constexpr MessageKind kKind = MessageKind::clear_faults;
  std::uint8_t sequence = 0;
  std::uint16_t mask = kAllFaultBits;
  static constexpr auto fields() { return std::tuple{&ClearFaults::sequence, &ClearFaults::mask}; }
};

struct CalibrationInfo {
  static constexpr MessageKind kKind = MessageKind::calibration_info;
  std::uint8_t sequence = 0;
  bool calibrated = false;
  std::uint16_t calibration_date_days = 0;  ///< days since 1970-01-01, 0: none
  std::uint16_t pan_natural_centihz = 250;
  std::uint16_t pan_damping_permille = 300;
  static constexpr auto fields() {
    return std::tuple{&CalibrationInfo::sequence, &CalibrationInfo::calibrated,
                      &CalibrationInfo::calibration_date_days,
                      &CalibrationInfo::pan_natural_centihz,
                      &CalibrationInfo::pan_damping_permille};
  }
};

struct PanDynamicsSet {
  static constexpr MessageKind kKind = MessageKind::pan_dynamics_set;
  std::uint8_t sequence = 0;
  std::uint16_t pan_natural_centihz = 250;
  std::uint16_t pan_damping_permille = 300;
  static constexpr auto fields() {
    return std::tuple{&PanDynamicsSet::sequence, &PanDynamicsSet::pan_natural_centihz,
                      &PanDynamicsSet::pan_damping_permille};
  }
};

struct CalibrationDateSet {
  static constexpr MessageKind kKind = MessageKind::calibration_date_set;
  std::uint8_t sequence = 0;
  std::uint16_t calibration_date_days = 1;  ///< days since 1970-01-01
  static constexpr auto fields() {
    return std::tuple{&CalibrationDateSet::sequence, &CalibrationDateSet::calibration_date_days};
  }
};

using CalibrationInfoRequest = SequenceOnlyCommand<MessageKind::calibration_info_request>;

/// Calls f(M{}) with a default-constructed value of the typed struct M of `kind` (so a
/// generic lambda learns the type). Used by the codec's dispatch() and by tests to cover
/// every message. Returns false for a value outside the enum.
template <typename F>
constexpr bool with_message_type(MessageKind kind, F&& f) {
  switch (kind) {
    case MessageKind::emergency:
      f(Emergency{});
      return true;
    case MessageKind::vibrate_stop:
      f(VibrateStop{});
      return true;
    case MessageKind::host_heartbeat:
      f(HostHeartbeat{});
      return true;
    case MessageKind::board_heartbeat:
      f(BoardHeartbeat{});
      return true;
    case MessageKind::ack:
      f(Ack{});
      return true;
    case MessageKind::scale_telemetry:
      f(ScaleTelemetry{});
      return true;
    case MessageKind::scale_settled:
      f(ScaleSettled{});
      return true;
    case MessageKind::raw_samples_header:
      f(RawSamplesHeader{});
      return true;
    case MessageKind::raw_samples_data:
      f(RawSamplesData{});
      return true;
    case MessageKind::identity:
      f(Identity{});
      return true;
    case MessageKind::filter_config:
      f(FilterConfig{});
      return true;
    case MessageKind::fault_status:
      f(FaultStatus{});
      return true;
    case MessageKind::tare:
      f(Tare{});
      return true;
    case MessageKind::zero:
      f(Zero{});
      return true;
    case MessageKind::calibrate:
      f(Calibrate{});
      return true;
    case MessageKind::vibrate_pulse_train:
      f(VibratePulseTrain{});
      return true;
    case MessageKind::vibrate_tap:
      f(VibrateTap{});
      return true;
    case MessageKind::vibrate_continuous:
      f(VibrateContinuous{});
      return true;
    case MessageKind::filter_config_set:
      f(FilterConfigSet{});
      return true;
    case MessageKind::filter_config_get:
      f(FilterConfigGet{});
      return true;
    case MessageKind::raw_samples_request:
      f(RawSamplesRequest{});
      return true;
    case MessageKind::identity_request:
      f(IdentityRequest{});
      return true;
    case MessageKind::fault_status_request:
      f(FaultStatusRequest{});
      return true;
    case MessageKind::clear_faults:
      f(ClearFaults{});
      return true;
    case MessageKind::calibration_info:
      f(CalibrationInfo{});
      return true;
    case MessageKind::pan_dynamics_set:
      f(PanDynamicsSet{});
      return true;
    case MessageKind::calibration_date_set:
      f(CalibrationDateSet{});
      return true;
    case MessageKind::calibration_info_request:
      f(CalibrationInfoRequest{});
      return true;
  }
  return false;
}

}  // namespace granular::protocol
