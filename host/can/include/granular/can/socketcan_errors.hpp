#pragma once
// Interpretation of SocketCAN error frames (linux/can/error.h), apart from the socket so it
// can be tested without kernel CAN.
#include <cstdint>

#include "granular/can/can_bus.hpp"

namespace granular::can {

/// Updates `status` from one error frame: `can_id` with CAN_ERR_FLAG and the error class
/// bits, `data` its 8 data bytes. Counts the error frame; bus-off -> BusState::bus_off;
/// controller error-passive / warning -> error_passive (unless bus-off); "restarted" or
/// "back to error-active" -> active; controller overflows count as dropped frames;
/// last_error names the most recent cause.
void apply_error_frame(BusStatus& status, std::uint32_t can_id, const std::uint8_t data[8]);

}  // namespace granular::can
