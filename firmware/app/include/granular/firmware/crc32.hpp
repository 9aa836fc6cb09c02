#pragma once
// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, initial value and final XOR
// 0xFFFFFFFF): the check value of "123456789" is 0xCBF43926. Bitwise, no table (small
// image; the calibration page is checked once at boot).
#include <cstddef>
#include <cstdint>

namespace granular::firmware {

/// CRC-32 of `length` bytes. O(8 length); safe from any context.
std::uint32_t crc32(const std::uint8_t* data, std::size_t length);

}  // namespace granular::firmware
