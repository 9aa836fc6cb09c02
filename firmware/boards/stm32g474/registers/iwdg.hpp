#pragma once
// Independent watchdog (RM0440 section 42) and the Cortex-M system control block.
#include "mmio.hpp"

namespace granular::stm32 {

struct IwdgRegisters {
  reg32 KR, PR, RLR, SR, WINR;
};
inline IwdgRegisters& IWDG() {
  return peripheral<IwdgRegisters>(0x40003000U);
}
namespace iwdg {
inline constexpr std::uint32_t KEY_START = 0xCCCCU, KEY_FEED = 0xAAAAU, KEY_UNLOCK = 0x5555U;
}

inline reg32& SCB_CPACR() {
  return peripheral<reg32>(0xE000ED88U);
}
inline reg32& SCB_AIRCR() {
  return peripheral<reg32>(0xE000ED0CU);
}
inline reg32& NVIC_ISER(unsigned n) {
  return peripheral<reg32>(0xE000E100U + 4U * n);
}
inline constexpr unsigned kIrqExti0 = 6;

}  // namespace granular::stm32
