#pragma once
// Test-side bit packing, written independently of the codec, to build frames by hand.
#include <cstdint>

#include "granular/protocol/can_frame.hpp"

namespace granular::protocol::test {

/// Writes the low `len` bits of `value` at little-endian bit position `start` of f.data.
inline void put_bits(CanFrame& f, unsigned start, unsigned len, std::uint64_t value) {
  for (unsigned i = 0; i < len; ++i) {
    const unsigned bit = start + i;
    const auto mask = static_cast<std::uint8_t>(1U << (bit % 8));
    if ((value >> i) & 1U)
      f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] | mask);
    else
      f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] & ~mask);
  }
}

inline std::uint64_t get_bits(const CanFrame& f, unsigned start, unsigned len) {
  std::uint64_t v = 0;
  for (unsigned i = 0; i < len; ++i) {
    const unsigned bit = start + i;
    if ((f.data[bit / 8] >> (bit % 8)) & 1U) v |= std::uint64_t{1} << i;
  }
  return v;
}

}  // namespace granular::protocol::test
