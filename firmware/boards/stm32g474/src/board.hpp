#pragma once
// STM32G474 board support: clock tree, microsecond time, reset cause, and the drivers that
// implement the application's hardware interfaces. Pins (end-effector board rev A):
//   PA5/PA6/PA7 SPI1 SCK/MISO/MOSI (AF5), PA4 ADC chip select, PB0 ADC DRDY (EXTI0, falling)
//   PA0 TIM2_CH1 (AF1) motor PWM 20 kHz to the low-side MOSFET gate driver
//   PA11/PA12 FDCAN1 RX/TX (AF9), classic CAN 500 kbit/s
#include <cstdint>

#include "granular/firmware/hardware.hpp"

namespace granular::stm32 {

/// HSI16 -> PLL (M 4, N 85, R 2) = 170 MHz SYSCLK, range 1 boost, 4 flash wait states.
void clock_init_170mhz();
/// TIM5 as a free-running 1 MHz 32-bit counter, extended to 64 bits by micros().
void time_init();
/// Microseconds since time_init(). Call at least every 71 minutes (wrap detection).
std::uint64_t micros();
/// Reads and clears the RCC reset flags.
firmware::ResetCause read_and_clear_reset_cause();

/// TIM2 CH1 PWM at 20 kHz.
class MotorPwm final : public firmware::PwmOutput {
 public:
  void init();
  void set_duty(float duty_0_1) override;
};

/// FDCAN1 in classic mode, 500 kbit/s, sample point 87.6 %, FIFO 0 receive (polled).
class Fdcan final : public firmware::CanTransmitter {
 public:
  void init();
  bool transmit(const protocol::CanFrame& frame) override;
  [[nodiscard]] bool bus_off() const override;
  void request_bus_off_recovery() override;
  /// Takes one received frame from FIFO 0; false if empty.
  bool receive(protocol::CanFrame& frame);
};

/// IWDG: LSI / 32, reload 100 -> 100 ms timeout. Started by start(); cannot be stopped.
class IndependentWatchdog final : public firmware::Watchdog {
 public:
  void start();
  void feed() override;
};

/// The last 2 KiB flash page (bank 2, page 127) for the calibration.
class CalibrationFlash final : public firmware::NonVolatileStorage {
 public:
  [[nodiscard]] std::size_t size_bytes() const override { return 2048; }
  bool read(std::uint8_t* destination, std::size_t length) const override;
  bool erase_and_write(const std::uint8_t* source, std::size_t length) override;
};

/// ADS1220 on SPI1 with DRDY on EXTI0: a driver state machine (reset, configure, run,
/// fault). The EXTI interrupt only timestamps and flags; poll() reads the sample.
class Ads1220 {
 public:
  enum class State : std::uint8_t { reset, configure, run, fault };
  void init();
  /// Returns true with a sample when one was ready. Re-configures after 5 ms without DRDY;
  /// after 3 failed configurations the state is fault (a full reset is tried every 100 ms).
  bool poll(std::uint64_t now_us, std::int32_t& counts, std::uint64_t& t_us);
  [[nodiscard]] State state() const { return state_; }
  /// Called by the EXTI0 handler.
  static void on_data_ready_interrupt();

 private:
  bool configure();
  State state_ = State::reset;
  std::uint64_t last_sample_us_ = 0;
  std::uint64_t state_since_us_ = 0;
  int failures_ = 0;
};

}  // namespace granular::stm32
