#pragma once
#include <cstdint>

#include "granular/protocol/can_frame.hpp"

namespace granular::can::test {

/// A frame whose id, length and bytes all derive from n, so loss, reordering or corruption
/// show up as a mismatch.
inline protocol::CanFrame numbered_frame(unsigned n) {
  protocol::CanFrame f{};
  f.id = static_cast<std::uint16_t>(n % 0x800);
  f.length = static_cast<std::uint8_t>(n % 9);
  for (unsigned i = 0; i < f.length; ++i) f.data[i] = static_cast<std::uint8_t>(n * 7 + i * 31);
  return f;
}

inline bool same(const protocol::CanFrame& a, const protocol::CanFrame& b) {
  if (a.id != b.id || a.length != b.length) return false;
  for (unsigned i = 0; i < a.length; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

}  // namespace granular::can::test
