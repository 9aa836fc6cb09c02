#include "board.hpp"
#include "registers/gpio.hpp"
#include "registers/iwdg.hpp"
#include "registers/rcc.hpp"
#include "registers/spi.hpp"

namespace granular::stm32 {
namespace {

volatile bool data_ready = false;
volatile std::uint32_t data_ready_tick = 0;

// ADS1220 commands and configuration: AIN0/AIN1, gain 128, PGA on; 1000 SPS normal mode,
// continuous conversion; internal 2.048 V reference; 50/60 Hz rejection off (the low-pass
// does it); DRDY pin only.
constexpr std::uint8_t kCmdReset = 0x06, kCmdStart = 0x08, kCmdWriteRegisters = 0x43,
                       kCmdReadRegisters = 0x23;
constexpr std::uint8_t kConfig[4] = {0x0E, 0xC4, 0x00, 0x00};
constexpr unsigned kCsPin = 4;
constexpr std::uint64_t kSampleTimeoutUs = 5'000;
constexpr int kMaxConfigureFailures = 3;

std::uint8_t transfer(std::uint8_t out) {
  SpiRegisters& s = SPI1();
  while ((s.SR & spi::SR_TXE) == 0) {
  }
  *reinterpret_cast<volatile std::uint8_t*>(&s.DR) = out;
  while ((s.SR & spi::SR_RXNE) == 0) {
  }
  return *reinterpret_cast<volatile std::uint8_t*>(&s.DR);
}

void select() {
  gpio::reset(GPIOA(), kCsPin);
}
void deselect() {
  while ((SPI1().SR & spi::SR_BSY) != 0) {
  }
  gpio::set(GPIOA(), kCsPin);
}
void delay_us(std::uint64_t us) {
  const std::uint64_t until = micros() + us;
  while (micros() < until) {
  }
}

}  // namespace

extern "C" void EXTI0_IRQHandler() {
  EXTI().PR1 = 1U;  // clear the pending bit
  Ads1220::on_data_ready_interrupt();
}

void Ads1220::on_data_ready_interrupt() {
  data_ready_tick = static_cast<std::uint32_t>(micros());
  data_ready = true;
}

void Ads1220::init() {
  set_bits(RCC().AHB2ENR, rcc::AHB2ENR_GPIOA | rcc::AHB2ENR_GPIOB);
  set_bits(RCC().APB2ENR, rcc::APB2ENR_SPI1 | rcc::APB2ENR_SYSCFG);
  gpio::configure(GPIOA(), 5, gpio::Mode::alternate, 5);
  gpio::configure(GPIOA(), 6, gpio::Mode::alternate, 5);
  gpio::configure(GPIOA(), 7, gpio::Mode::alternate, 5);
  gpio::set(GPIOA(), kCsPin);
  gpio::configure(GPIOA(), kCsPin, gpio::Mode::output);
  gpio::configure(GPIOB(), 0, gpio::Mode::input);
  // SPI mode 1 (CPOL 0, CPHA 1), master, 170 MHz / 64 = 2.66 MHz, 8-bit frames.
  SpiRegisters& s = SPI1();
  s.CR1 = spi::CR1_MSTR | spi::CR1_CPHA | spi::CR1_SSM | spi::CR1_SSI | (5U << spi::CR1_BR_SHIFT);
  s.CR2 = spi::CR2_DS_8BIT | spi::CR2_FRXTH;
  set_bits(s.CR1, spi::CR1_SPE);
  // DRDY on PB0: EXTI0, falling edge.
  write_field(SYSCFG().EXTICR[0], 0xFU, 0, 1U);  // port B
  set_bits(EXTI().FTSR1, 1U);
  set_bits(EXTI().IMR1, 1U);
  NVIC_ISER(0) = 1U << kIrqExti0;
  state_ = State::reset;
}

bool Ads1220::configure() {
  select();
  transfer(kCmdReset);
  deselect();
  delay_us(100);
  select();
  transfer(kCmdWriteRegisters);
  for (std::uint8_t b : kConfig) transfer(b);
  deselect();
  select();
  transfer(kCmdReadRegisters);
  bool matches = true;
  for (std::uint8_t b : kConfig) matches = transfer(0xFF) == b && matches;
  deselect();
  if (!matches) return false;
  select();
  transfer(kCmdStart);
  deselect();
  return true;
}

bool Ads1220::poll(std::uint64_t now_us, std::int32_t& counts, std::uint64_t& t_us) {
  switch (state_) {
    case State::reset:
    case State::configure:
      if (configure()) {
        state_ = State::run;
        failures_ = 0;
        last_sample_us_ = now_us;
      } else if (++failures_ >= kMaxConfigureFailures) {
        state_ = State::fault;
      }
      state_since_us_ = now_us;
      return false;
    case State::fault:
      if (now_us - state_since_us_ >= 100'000) {  // full reset, another round of tries
        failures_ = 0;
        state_ = State::reset;
      }
      return false;
    case State::run:
      break;
  }
  if (!data_ready) {
    if (now_us - last_sample_us_ > kSampleTimeoutUs) state_ = State::configure;
    return false;
  }
  data_ready = false;
  select();
  std::uint32_t raw = 0;
  for (int i = 0; i < 3; ++i) raw = (raw << 8) | transfer(0xFF);
  deselect();
  // Sign-extend 24 bits.
  counts = static_cast<std::int32_t>(raw << 8) >> 8;
  const std::uint32_t low = data_ready_tick;
  t_us = (now_us & ~0xFFFFFFFFULL) | low;
  if (t_us > now_us) t_us -= 0x100000000ULL;
  last_sample_us_ = now_us;
  return true;
}

}  // namespace granular::stm32
