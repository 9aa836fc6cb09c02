#pragma once
// Result codes: what a decoder returns and what the board puts in every acknowledgement.
// Freestanding.
#include <cstdint>

namespace granular::protocol {

/// The outcome of decoding a frame or of executing a command. The numeric values are on the
/// wire (the `result` signal of the Ack message): never renumber, only append.
enum class Result : std::uint8_t {
  ok = 0,                   ///< decoded / executed
  unknown_id = 1,           ///< the identifier is no message of this protocol
  wrong_length = 2,         ///< the data length differs from the message's defined length
  out_of_range = 3,         ///< a signal's raw value lies outside its defined range
  busy = 4,                 ///< the board is executing a conflicting command (e.g. calibrating)
  actuators_disabled = 5,   ///< an actuator command without a live host heartbeat (enable flag)
  not_stable = 6,           ///< tare/zero/calibrate: the reading did not settle in time
  invalid_state = 7,        ///< not allowed in the node's present state (e.g. fault latched)
  calibration_invalid = 8,  ///< two-point calibration points too close / gain out of bounds
  internal_error = 9,       ///< the board failed for a reason of its own
};

/// Highest Result value defined by this protocol version.
inline constexpr std::uint8_t kMaxResult = 9;

/// Short lower-case name of a result ("ok", "wrong_length", ...); "unknown" for values not
/// defined. Never null.
[[nodiscard]] constexpr const char* to_string(Result r) {
  switch (r) {
    case Result::ok:
      return "ok";
    case Result::unknown_id:
      return "unknown_id";
    case Result::wrong_length:
      return "wrong_length";
    case Result::out_of_range:
      return "out_of_range";
    case Result::busy:
      return "busy";
    case Result::actuators_disabled:
      return "actuators_disabled";
    case Result::not_stable:
      return "not_stable";
    case Result::invalid_state:
      return "invalid_state";
    case Result::calibration_invalid:
      return "calibration_invalid";
    case Result::internal_error:
      return "internal_error";
  }
  return "unknown";
}

}  // namespace granular::protocol
