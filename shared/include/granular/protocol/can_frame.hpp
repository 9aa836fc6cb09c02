#pragma once
// A classic CAN 2.0A frame as every transport carries it (SocketCAN, in-memory bus,
// user-space bus across processes, FDCAN on the board). Freestanding: no heap, no OS.
#include <cstdint>

namespace granular::protocol {

/// Highest 11-bit (standard) identifier.
inline constexpr std::uint16_t kMaxStandardId = 0x7FF;
/// Classic CAN carries at most 8 data bytes.
inline constexpr std::uint8_t kMaxDataLength = 8;

struct CanFrame {
  std::uint16_t id = 0;     ///< 11-bit standard identifier (0..0x7FF)
  std::uint8_t length = 0;  ///< data length code, 0..8
  std::uint8_t data[kMaxDataLength] = {};
};

}  // namespace granular::protocol
