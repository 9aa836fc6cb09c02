#pragma once
// GPIO, SYSCFG (EXTI routing) and EXTI registers (RM0440 sections 9, 10, 15).
#include "mmio.hpp"

namespace granular::stm32 {

struct GpioRegisters {
  reg32 MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2], BRR;
};
static_assert(sizeof(GpioRegisters) == 0x2C);
inline GpioRegisters& GPIOA() {
  return peripheral<GpioRegisters>(0x48000000U);
}
inline GpioRegisters& GPIOB() {
  return peripheral<GpioRegisters>(0x48000400U);
}

namespace gpio {
enum class Mode : std::uint32_t { input = 0, output = 1, alternate = 2, analog = 3 };
inline void configure(GpioRegisters& port, unsigned pin, Mode mode, std::uint32_t alternate = 0) {
  write_field(port.MODER, 3U, pin * 2U, static_cast<std::uint32_t>(mode));
  write_field(port.OSPEEDR, 3U, pin * 2U, 3U);  // very high speed
  if (mode == Mode::alternate) write_field(port.AFR[pin / 8U], 0xFU, (pin % 8U) * 4U, alternate);
}
inline void set(GpioRegisters& port, unsigned pin) {
  port.BSRR = 1U << pin;
}
inline void reset(GpioRegisters& port, unsigned pin) {
  port.BSRR = 1U << (pin + 16U);
}
}  // namespace gpio

struct SyscfgRegisters {
  reg32 MEMRMP, CFGR1, EXTICR[4], SCSR, CFGR2, SWPR, SKR;
};
inline SyscfgRegisters& SYSCFG() {
  return peripheral<SyscfgRegisters>(0x40010000U);
}

struct ExtiRegisters {
  reg32 IMR1, EMR1, RTSR1, FTSR1, SWIER1, PR1;
};
inline ExtiRegisters& EXTI() {
  return peripheral<ExtiRegisters>(0x40010400U);
}

}  // namespace granular::stm32
