#pragma once
#include <cstdint>

namespace granular::protocol {

/// Protocol version: the major number changes on any incompatible change of an id, a layout
/// or a scaling; the minor number on compatible additions. The host refuses a board whose
/// major number differs from its own.
inline constexpr std::uint8_t kProtocolVersionMajor = 1;
inline constexpr std::uint8_t kProtocolVersionMinor =
    1;  ///< 1: calibration info, pan dynamics, calibration date

}  // namespace granular::protocol
