#pragma once
// SPI registers (RM0440 section 39).
#include "mmio.hpp"

namespace granular::stm32 {

struct SpiRegisters {
  reg32 CR1, CR2, SR, DR, CRCPR, RXCRCR, TXCRCR, I2SCFGR, I2SPR;
};
static_assert(sizeof(SpiRegisters) == 0x24);
inline SpiRegisters& SPI1() {
  return peripheral<SpiRegisters>(0x40013000U);
}

namespace spi {
inline constexpr std::uint32_t CR1_CPHA = 1U << 0, CR1_MSTR = 1U << 2, CR1_SPE = 1U << 6,
                               CR1_SSI = 1U << 8, CR1_SSM = 1U << 9;
inline constexpr unsigned CR1_BR_SHIFT = 3;
inline constexpr std::uint32_t CR2_DS_8BIT = 7U << 8, CR2_FRXTH = 1U << 12;
inline constexpr std::uint32_t SR_RXNE = 1U << 0, SR_TXE = 1U << 1, SR_BSY = 1U << 7;
}  // namespace spi

}  // namespace granular::stm32
