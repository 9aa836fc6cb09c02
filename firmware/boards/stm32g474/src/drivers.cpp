#include <cstring>

#include "board.hpp"
#include "registers/fdcan.hpp"
#include "registers/gpio.hpp"
#include "registers/iwdg.hpp"
#include "registers/rcc.hpp"
#include "registers/tim.hpp"

extern "C" const std::uint8_t _calibration_page[];

namespace granular::stm32 {

// ---------------- PWM: TIM2 CH1 on PA0 (AF1), 170 MHz / 8500 = 20 kHz
namespace {
constexpr std::uint32_t kPwmPeriodTicks = 8500;
}

void MotorPwm::init() {
  set_bits(RCC().AHB2ENR, rcc::AHB2ENR_GPIOA);
  set_bits(RCC().APB1ENR1, rcc::APB1ENR1_TIM2);
  gpio::configure(GPIOA(), 0, gpio::Mode::alternate, 1);
  TimRegisters& t = TIM2();
  t.PSC = 0;
  t.ARR = kPwmPeriodTicks - 1U;
  t.CCR1 = 0;
  t.CCMR1 = tim::CCMR1_OC1M_PWM1 | tim::CCMR1_OC1PE;
  t.CCER = tim::CCER_CC1E;
  t.CR1 = tim::CR1_ARPE;
  t.EGR = tim::EGR_UG;
  set_bits(t.CR1, tim::CR1_CEN);
}

void MotorPwm::set_duty(float duty_0_1) {
  float d = duty_0_1 < 0.0F ? 0.0F : (duty_0_1 > 1.0F ? 1.0F : duty_0_1);
  TIM2().CCR1 = static_cast<std::uint32_t>(d * static_cast<float>(kPwmPeriodTicks) + 0.5F);
}

// ---------------- FDCAN1 classic on PA11/PA12 (AF9)
namespace {
volatile std::uint32_t* element(std::uintptr_t base, std::uint32_t index) {
  return reinterpret_cast<volatile std::uint32_t*>(base + index * fdcan::kElementBytes);
}
}  // namespace

void Fdcan::init() {
  set_bits(RCC().AHB2ENR, rcc::AHB2ENR_GPIOA);
  write_field(RCC().CCIPR, 3U, rcc::CCIPR_FDCANSEL_SHIFT, 2U);  // kernel clock PCLK1 170 MHz
  set_bits(RCC().APB1ENR1, rcc::APB1ENR1_FDCAN);
  gpio::configure(GPIOA(), 11, gpio::Mode::alternate, 9);
  gpio::configure(GPIOA(), 12, gpio::Mode::alternate, 9);
  FdcanRegisters& c = FDCAN1();
  set_bits(c.CCCR, fdcan::CCCR_INIT);
  while ((c.CCCR & fdcan::CCCR_INIT) == 0) {
  }
  set_bits(c.CCCR, fdcan::CCCR_CCE);
  // Classic CAN (FDOE = 0, BRSE = 0), automatic retransmission on.
  auto* ram = reinterpret_cast<volatile std::uint32_t*>(fdcan::kMessageRam);
  for (std::uint32_t i = 0; i < fdcan::kMessageRamWords; ++i) ram[i] = 0;
  // 170 MHz / 2 = 85 MHz: 1 + 148 + 21 = 170 tq per bit = 500 kbit/s, sample point 87.6 %.
  c.NBTP = (20U << fdcan::NBTP_NSJW_SHIFT) | (1U << fdcan::NBTP_NBRP_SHIFT) |
           (147U << fdcan::NBTP_NTSEG1_SHIFT) | (20U << fdcan::NBTP_NTSEG2_SHIFT);
  // No filters: accept every standard data frame into FIFO 0 (the decoder checks the id);
  // reject remote frames and extended ids.
  c.RXGFC = fdcan::RXGFC_RRFS | fdcan::RXGFC_RRFE | (2U << 2U);  // ANFE = reject extended
  c.TXBC = 0;                                                    // FIFO mode
  clear_bits(c.CCCR, fdcan::CCCR_CCE);
  clear_bits(c.CCCR, fdcan::CCCR_INIT);
  while ((c.CCCR & fdcan::CCCR_INIT) != 0) {
  }
}

bool Fdcan::transmit(const protocol::CanFrame& frame) {
  FdcanRegisters& c = FDCAN1();
  if (bus_off() || (c.TXFQS & fdcan::TXFQS_TFQF) != 0) return false;
  const std::uint32_t index = (c.TXFQS >> fdcan::TXFQS_TFQPI_SHIFT) & 3U;
  volatile std::uint32_t* e = element(fdcan::kTxBuffers, index);
  e[0] = static_cast<std::uint32_t>(frame.id & 0x7FFU) << 18;
  e[1] = static_cast<std::uint32_t>(frame.length & 0xFU) << 16;
  std::uint32_t words[2] = {};
  std::memcpy(words, frame.data, sizeof frame.data);
  e[2] = words[0];
  e[3] = words[1];
  c.TXBAR = 1U << index;
  return true;
}

bool Fdcan::bus_off() const {
  return (FDCAN1().PSR & fdcan::PSR_BO) != 0;
}

void Fdcan::request_bus_off_recovery() {
  // The controller set INIT on bus-off; clearing it starts the 128 x 11 recessive bits wait.
  clear_bits(FDCAN1().CCCR, fdcan::CCCR_INIT);
}

bool Fdcan::receive(protocol::CanFrame& frame) {
  FdcanRegisters& c = FDCAN1();
  if ((c.RXF0S & fdcan::RXF0S_F0FL_MASK) == 0) return false;
  const std::uint32_t index = (c.RXF0S >> fdcan::RXF0S_F0GI_SHIFT) & 3U;
  volatile std::uint32_t* e = element(fdcan::kRxFifo0, index);
  frame.id = static_cast<std::uint16_t>((e[0] >> 18) & 0x7FFU);
  const std::uint32_t dlc = (e[1] >> 16) & 0xFU;
  frame.length = static_cast<std::uint8_t>(dlc > 8U ? 8U : dlc);
  const std::uint32_t words[2] = {e[2], e[3]};
  std::memcpy(frame.data, words, sizeof frame.data);
  c.RXF0A = index;
  return true;
}

// ---------------- IWDG: 32 kHz LSI / 32 = 1 kHz, reload 99 -> 100 ms
void IndependentWatchdog::start() {
  IwdgRegisters& w = IWDG();
  w.KR = iwdg::KEY_START;
  w.KR = iwdg::KEY_UNLOCK;
  w.PR = 3U;
  w.RLR = 99U;
  while (w.SR != 0) {
  }
  w.KR = iwdg::KEY_FEED;
}

void IndependentWatchdog::feed() {
  IWDG().KR = iwdg::KEY_FEED;
}

// ---------------- Flash page: bank 2 page 127 (dual-bank, 2 KiB pages)
bool CalibrationFlash::read(std::uint8_t* destination, std::size_t length) const {
  if (length > size_bytes()) return false;
  std::memcpy(destination, _calibration_page, length);
  return true;
}

bool CalibrationFlash::erase_and_write(const std::uint8_t* source, std::size_t length) {
  if (length > size_bytes()) return false;
  FlashRegisters& f = FLASH();
  auto wait = [&f] {
    while ((f.SR & flash::SR_BSY) != 0) {
    }
    return (f.SR & flash::SR_ERRORS) == 0;
  };
  if ((f.CR & flash::CR_LOCK) != 0) {
    f.KEYR = flash::KEY1;
    f.KEYR = flash::KEY2;
  }
  f.SR = flash::SR_ERRORS | flash::SR_EOP;  // clear old flags
  bool ok = wait();
  f.CR = flash::CR_PER | flash::CR_BKER | (127U << flash::CR_PNB_SHIFT);
  set_bits(f.CR, flash::CR_STRT);
  ok = wait() && ok;
  f.CR = flash::CR_PG;
  auto* target = reinterpret_cast<volatile std::uint32_t*>(
      reinterpret_cast<std::uintptr_t>(_calibration_page));
  for (std::size_t offset = 0; ok && offset < length; offset += 8) {
    std::uint32_t words[2] = {0xFFFFFFFFU, 0xFFFFFFFFU};
    std::memcpy(words, source + offset, length - offset < 8 ? length - offset : 8);
    target[offset / 4] = words[0];  // a double word: both halves, in order
    target[offset / 4 + 1] = words[1];
    ok = wait();
  }
  f.CR = flash::CR_LOCK;
  return ok;
}

}  // namespace granular::stm32
