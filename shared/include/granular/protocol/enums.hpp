#pragma once
// Enumerated signal values of the protocol (node state, host state, error codes, board
// kinds) and the fault bit mask. The numeric values are on the wire: never renumber, only
// append (and bump the minor protocol version). Freestanding.
#include <cstdint>

namespace granular::protocol {

/// State of the board, in its heartbeat and emergency frames.
enum class NodeState : std::uint8_t {
  boot = 0,         ///< initialising; ignores actuator commands
  standby = 1,      ///< running, no (enabling) host heartbeat yet: actuators off
  operational = 2,  ///< host heartbeat with enable flag present: actuators may run
  failsafe = 3,     ///< host heartbeat lost: actuators forced off until it returns
  fault = 4,        ///< a fault is latched: actuators off until clear_faults
};
inline constexpr std::uint8_t kMaxNodeState = 4;

/// State of the host, in its heartbeat.
enum class HostState : std::uint8_t {
  idle = 0,      ///< connected, not dispensing
  active = 1,    ///< a job runs
  stopping = 2,  ///< shutting down: the board should stop actuators
};
inline constexpr std::uint8_t kMaxHostState = 2;

/// Error codes of the emergency frame. Each code c (1..kMaxErrorCode) also owns bit (c-1)
/// of the fault masks (heartbeat `active_faults`, fault status, clear_faults `mask`).
enum class ErrorCode : std::uint8_t {
  heartbeat_lost = 1,       ///< no host heartbeat within kHostHeartbeatTimeoutMs
  adc_fault = 2,            ///< the load-cell ADC stopped delivering or reports an error
  scale_overload = 3,       ///< reading beyond the load cell's range
  motor_fault = 4,          ///< vibration motor driver fault (overcurrent, open load)
  can_bus_off = 5,          ///< the CAN controller went bus-off and recovered
  can_overrun = 6,          ///< received or transmit queue overflowed, frames lost
  watchdog_reset = 7,       ///< the last reset came from the watchdog
  calibration_invalid = 8,  ///< stored calibration missing or implausible
  internal = 9,             ///< any other failure of the board
};
inline constexpr std::uint8_t kMaxErrorCode = 9;

/// Fault bit of an error code in the 16-bit fault masks.
[[nodiscard]] constexpr std::uint16_t fault_bit(ErrorCode c) {
  return static_cast<std::uint16_t>(1U << (static_cast<unsigned>(c) - 1U));
}
/// All fault bits defined by this protocol version.
inline constexpr std::uint16_t kAllFaultBits =
    static_cast<std::uint16_t>((1U << kMaxErrorCode) - 1U);

/// Kind of board in the identity message.
enum class BoardKind : std::uint8_t {
  unknown = 0,
  simulated = 1,  ///< firmware/boards/sim (Linux)
  stm32g474 = 2,  ///< the real end-effector board
  qemu = 3,       ///< the firmware under QEMU
};
inline constexpr std::uint8_t kMaxBoardKind = 3;

[[nodiscard]] constexpr const char* to_string(NodeState s) {
  switch (s) {
    case NodeState::boot:
      return "boot";
    case NodeState::standby:
      return "standby";
    case NodeState::operational:
      return "operational";
    case NodeState::failsafe:
      return "failsafe";
    case NodeState::fault:
      return "fault";
  }
  return "unknown";
}
[[nodiscard]] constexpr const char* to_string(HostState s) {
  switch (s) {
    case HostState::idle:
      return "idle";
    case HostState::active:
      return "active";
    case HostState::stopping:
      return "stopping";
  }
  return "unknown";
}
[[nodiscard]] constexpr const char* to_string(ErrorCode c) {
  switch (c) {
    case ErrorCode::heartbeat_lost:
      return "heartbeat_lost";
    case ErrorCode::adc_fault:
      return "adc_fault";
    case ErrorCode::scale_overload:
      return "scale_overload";
    case ErrorCode::motor_fault:
      return "motor_fault";
    case ErrorCode::can_bus_off:
      return "can_bus_off";
    case ErrorCode::can_overrun:
      return "can_overrun";
    case ErrorCode::watchdog_reset:
      return "watchdog_reset";
    case ErrorCode::calibration_invalid:
      return "calibration_invalid";
    case ErrorCode::internal:
      return "internal";
  }
  return "unknown";
}
[[nodiscard]] constexpr const char* to_string(BoardKind k) {
  switch (k) {
    case BoardKind::unknown:
      return "unknown";
    case BoardKind::simulated:
      return "simulated";
    case BoardKind::stm32g474:
      return "stm32g474";
    case BoardKind::qemu:
      return "qemu";
  }
  return "unknown";
}

}  // namespace granular::protocol
