#include "board.hpp"
#include "registers/rcc.hpp"
#include "registers/tim.hpp"

namespace granular::stm32 {

void clock_init_170mhz() {
  RccRegisters& rcc = RCC();
  set_bits(rcc.APB1ENR1, rcc::APB1ENR1_PWR);
  // Range 1 boost mode is required above 150 MHz.
  clear_bits(PWR().CR5, pwr::CR5_R1MODE);
  while ((PWR().SR2 & pwr::SR2_VOSF) != 0) {
  }
  set_bits(rcc.CR, rcc::CR_HSION);
  while ((rcc.CR & rcc::CR_HSIRDY) == 0) {
  }
  // 4 wait states at 170 MHz, prefetch and caches on.
  FLASH().ACR = (FLASH().ACR & ~flash::ACR_LATENCY_MASK) | 4U | flash::ACR_PRFTEN |
                flash::ACR_ICEN | flash::ACR_DCEN;
  while ((FLASH().ACR & flash::ACR_LATENCY_MASK) != 4U) {
  }
  clear_bits(rcc.CR, rcc::CR_PLLON);
  while ((rcc.CR & rcc::CR_PLLRDY) != 0) {
  }
  // 16 MHz / M(4) = 4 MHz, x N(85) = 340 MHz VCO, / R(2) = 170 MHz.
  rcc.PLLCFGR = rcc::PLLCFGR_SRC_HSI16 | ((4U - 1U) << rcc::PLLCFGR_M_SHIFT) |
                (85U << rcc::PLLCFGR_N_SHIFT) | (0U << rcc::PLLCFGR_R_SHIFT) | rcc::PLLCFGR_PLLREN;
  set_bits(rcc.CR, rcc::CR_PLLON);
  while ((rcc.CR & rcc::CR_PLLRDY) == 0) {
  }
  // Switch through AHB / 2 for at least 1 us (RM0440: avoid a current step), then / 1.
  write_field(rcc.CFGR, 0xFU, rcc::CFGR_HPRE_SHIFT, 0x8U);
  rcc.CFGR = (rcc.CFGR & ~3U) | rcc::CFGR_SW_PLL;
  while ((rcc.CFGR & rcc::CFGR_SWS_MASK) != rcc::CFGR_SWS_PLL) {
  }
  for (int i = 0; i < 200; ++i) __asm volatile("nop");
  write_field(rcc.CFGR, 0xFU, rcc::CFGR_HPRE_SHIFT, 0x0U);
}

namespace {
std::uint32_t last_count = 0;
std::uint64_t high_bits = 0;
}  // namespace

void time_init() {
  set_bits(RCC().APB1ENR1, rcc::APB1ENR1_TIM5);
  TimRegisters& t = TIM5();
  t.PSC = 170U - 1U;  // 1 MHz
  t.ARR = 0xFFFFFFFFU;
  t.EGR = tim::EGR_UG;
  t.CR1 = tim::CR1_CEN;
}

std::uint64_t micros() {
  const std::uint32_t now = TIM5().CNT;
  if (now < last_count) high_bits += 0x100000000ULL;
  last_count = now;
  return high_bits | now;
}

firmware::ResetCause read_and_clear_reset_cause() {
  const std::uint32_t csr = RCC().CSR;
  set_bits(RCC().CSR, rcc::CSR_RMVF);
  if ((csr & (rcc::CSR_IWDGRSTF | rcc::CSR_WWDGRSTF)) != 0) return firmware::ResetCause::watchdog;
  if ((csr & rcc::CSR_SFTRSTF) != 0) return firmware::ResetCause::software;
  if ((csr & rcc::CSR_BORRSTF) != 0) return firmware::ResetCause::brown_out;
  if ((csr & rcc::CSR_PINRSTF) != 0) return firmware::ResetCause::pin;
  return firmware::ResetCause::power_on;
}

}  // namespace granular::stm32
