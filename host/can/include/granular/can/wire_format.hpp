#pragma once
// The SocketCAN `struct can_frame` byte layout (16 bytes), used by UdpCanBus datagrams:
//   bytes 0..3  can_id, little-endian (bits 0..10 the standard id; bit 31 EFF, bit 30 RTR,
//               bit 29 ERR flags)
//   byte  4     len (DLC, 0..8)
//   bytes 5..7  padding / reserved, 0
//   bytes 8..15 data (unused bytes 0)
// On a little-endian Linux host this is exactly the kernel's struct can_frame.
#include <array>
#include <cstddef>
#include <cstdint>

#include "granular/protocol/can_frame.hpp"

namespace granular::can {

inline constexpr std::size_t kWireFrameSize = 16;
inline constexpr std::uint32_t kWireEffFlag = 0x80000000U;
inline constexpr std::uint32_t kWireRtrFlag = 0x40000000U;
inline constexpr std::uint32_t kWireErrFlag = 0x20000000U;

/// The 16 bytes of `frame`. Precondition: is_valid_frame(frame).
[[nodiscard]] std::array<std::uint8_t, kWireFrameSize> to_wire(const protocol::CanFrame& frame);

enum class WireResult : std::uint8_t {
  ok,
  wrong_size,    ///< not 16 bytes
  not_standard,  ///< extended, remote or error frame (not carried by this protocol)
  bad_length,    ///< len > 8
};

/// Parses 16 bytes into `out`; `out` unchanged unless ok.
[[nodiscard]] WireResult from_wire(const std::uint8_t* bytes, std::size_t size,
                                   protocol::CanFrame& out);

}  // namespace granular::can
