#pragma once
// RCC, PWR and FLASH-interface registers used by the clock tree (RM0440 sections 5, 6, 7).
#include "mmio.hpp"

namespace granular::stm32 {

struct RccRegisters {
  reg32 CR, ICSCR, CFGR, PLLCFGR, reserved0[2], CIER, CIFR, CICR, reserved1, AHB1RSTR, AHB2RSTR,
      AHB3RSTR, reserved2, APB1RSTR1, APB1RSTR2, APB2RSTR, reserved3, AHB1ENR, AHB2ENR, AHB3ENR,
      reserved4, APB1ENR1, APB1ENR2, APB2ENR, reserved5, AHB1SMENR, AHB2SMENR, AHB3SMENR, reserved6,
      APB1SMENR1, APB1SMENR2, APB2SMENR, reserved7, CCIPR, reserved8, BDCR, CSR, CRRCR, CCIPR2;
};
static_assert(sizeof(RccRegisters) == 0xA0);
inline RccRegisters& RCC() {
  return peripheral<RccRegisters>(0x40021000U);
}

namespace rcc {
inline constexpr std::uint32_t CR_HSION = 1U << 8, CR_HSIRDY = 1U << 10;
inline constexpr std::uint32_t CR_PLLON = 1U << 24, CR_PLLRDY = 1U << 25;
inline constexpr std::uint32_t CFGR_SW_PLL = 3U, CFGR_SWS_MASK = 3U << 2, CFGR_SWS_PLL = 3U << 2;
inline constexpr unsigned CFGR_HPRE_SHIFT = 4;
inline constexpr std::uint32_t PLLCFGR_SRC_HSI16 = 2U, PLLCFGR_PLLREN = 1U << 24;
inline constexpr unsigned PLLCFGR_M_SHIFT = 4, PLLCFGR_N_SHIFT = 8, PLLCFGR_R_SHIFT = 25;
inline constexpr std::uint32_t AHB2ENR_GPIOA = 1U << 0, AHB2ENR_GPIOB = 1U << 1;
inline constexpr std::uint32_t APB1ENR1_TIM2 = 1U << 0, APB1ENR1_TIM5 = 1U << 3;
inline constexpr std::uint32_t APB1ENR1_FDCAN = 1U << 25, APB1ENR1_PWR = 1U << 28;
inline constexpr std::uint32_t APB2ENR_SYSCFG = 1U << 0, APB2ENR_SPI1 = 1U << 12;
inline constexpr unsigned CCIPR_FDCANSEL_SHIFT = 24;  // 10: PCLK1
inline constexpr std::uint32_t CSR_RMVF = 1U << 23, CSR_OBLRSTF = 1U << 25, CSR_PINRSTF = 1U << 26,
                               CSR_BORRSTF = 1U << 27, CSR_SFTRSTF = 1U << 28,
                               CSR_IWDGRSTF = 1U << 29, CSR_WWDGRSTF = 1U << 30;
}  // namespace rcc

struct PwrRegisters {
  reg32 CR1, CR2, CR3, CR4, SR1, SR2, SCR, reserved0, PUCRA, PDCRA, PUCRB, PDCRB, PUCRC, PDCRC,
      PUCRD, PDCRD, PUCRE, PDCRE, PUCRF, PDCRF, PUCRG, PDCRG, reserved1[10], CR5;
};
static_assert(sizeof(PwrRegisters) == 0x84);
inline PwrRegisters& PWR() {
  return peripheral<PwrRegisters>(0x40007000U);
}
namespace pwr {
inline constexpr std::uint32_t CR5_R1MODE = 1U << 8;  // 0: range 1 boost mode (170 MHz)
inline constexpr std::uint32_t SR2_VOSF = 1U << 10;
}  // namespace pwr

struct FlashRegisters {
  reg32 ACR, PDKEYR, KEYR, OPTKEYR, SR, CR, ECCR, reserved0, OPTR, PCROP1SR, PCROP1ER, WRP1AR,
      WRP1BR, reserved1[4], PCROP2SR, PCROP2ER, WRP2AR, WRP2BR, reserved2[7], SEC1R, SEC2R;
};
static_assert(sizeof(FlashRegisters) == 0x78);
inline FlashRegisters& FLASH() {
  return peripheral<FlashRegisters>(0x40022000U);
}
namespace flash {
inline constexpr std::uint32_t ACR_LATENCY_MASK = 0xFU, ACR_PRFTEN = 1U << 8, ACR_ICEN = 1U << 9,
                               ACR_DCEN = 1U << 10;
inline constexpr std::uint32_t KEY1 = 0x45670123U, KEY2 = 0xCDEF89ABU;
inline constexpr std::uint32_t SR_BSY = 1U << 16, SR_EOP = 1U << 0, SR_ERRORS = 0x3FAU;
inline constexpr std::uint32_t CR_PG = 1U << 0, CR_PER = 1U << 1, CR_STRT = 1U << 16,
                               CR_BKER = 1U << 11, CR_LOCK = 1U << 31;
inline constexpr unsigned CR_PNB_SHIFT = 3;
}  // namespace flash

}  // namespace granular::stm32
