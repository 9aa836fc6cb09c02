#pragma once
// General-purpose timer registers (TIM2..TIM5, RM0440 section 29).
#include "mmio.hpp"

namespace granular::stm32 {

struct TimRegisters {
  reg32 CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR, RCR, CCR1, CCR2, CCR3,
      CCR4, BDTR;
};
inline TimRegisters& TIM2() {
  return peripheral<TimRegisters>(0x40000000U);
}
inline TimRegisters& TIM5() {
  return peripheral<TimRegisters>(0x40000C00U);
}

namespace tim {
inline constexpr std::uint32_t CR1_CEN = 1U << 0, CR1_ARPE = 1U << 7;
inline constexpr std::uint32_t EGR_UG = 1U << 0;
inline constexpr std::uint32_t CCMR1_OC1PE = 1U << 3, CCMR1_OC1M_PWM1 = 6U << 4;
inline constexpr std::uint32_t CCER_CC1E = 1U << 0;
}  // namespace tim

}  // namespace granular::stm32
