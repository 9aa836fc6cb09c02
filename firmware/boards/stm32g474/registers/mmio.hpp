#pragma once
// Memory-mapped register access for the STM32G474 register maps (RM0440).
#include <cstdint>

namespace granular::stm32 {

using reg32 = volatile std::uint32_t;

template <typename T>
inline T& peripheral(std::uintptr_t address) {
  return *reinterpret_cast<T*>(address);
}

inline void set_bits(reg32& r, std::uint32_t bits) {
  r = r | bits;
}
inline void clear_bits(reg32& r, std::uint32_t bits) {
  r = r & ~bits;
}
/// Replaces the field (mask << shift) with value.
inline void write_field(reg32& r, std::uint32_t mask, unsigned shift, std::uint32_t value) {
  r = (r & ~(mask << shift)) | ((value & mask) << shift);
}

}  // namespace granular::stm32
