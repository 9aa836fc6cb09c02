#include "granular/can/wire_format.hpp"

namespace granular::can {

std::array<std::uint8_t, kWireFrameSize> to_wire(const protocol::CanFrame& frame) {
  std::array<std::uint8_t, kWireFrameSize> b{};
  const std::uint32_t id = frame.id & protocol::kMaxStandardId;
  for (std::size_t i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(id >> (8U * i));
  b[4] = frame.length;
  for (std::size_t i = 0; i < frame.length && i < protocol::kMaxDataLength; ++i)
    b[8 + i] = frame.data[i];
  return b;
}

WireResult from_wire(const std::uint8_t* bytes, std::size_t size, protocol::CanFrame& out) {
  if (size != kWireFrameSize) return WireResult::wrong_size;
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < 4; ++i) id |= static_cast<std::uint32_t>(bytes[i]) << (8U * i);
  if ((id & (kWireEffFlag | kWireRtrFlag | kWireErrFlag)) != 0 || id > protocol::kMaxStandardId)
    return WireResult::not_standard;
  if (bytes[4] > protocol::kMaxDataLength) return WireResult::bad_length;
  protocol::CanFrame f{};
  f.id = static_cast<std::uint16_t>(id);
  f.length = bytes[4];
  for (std::size_t i = 0; i < f.length; ++i) f.data[i] = bytes[8 + i];
  out = f;
  return WireResult::ok;
}

}  // namespace granular::can
