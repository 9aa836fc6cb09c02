#pragma once
// The watchdog feeding policy: the independent watchdog is fed only while the main loop is
// healthy, so a hung loop, a stuck ADC or a stalled application resets the MCU.
//
// Healthy means: the loop called poll() (this is where feed_if_healthy runs), and the ADC
// delivered a sample within adc_timeout_us (after a start-up grace of the same length).
// The board's IWDG timeout must be longer than the longest healthy gap between polls
// (STM32G474 board: 100 ms IWDG, poll every loop iteration, ADC at 1 kHz).
#include <cstdint>

#include "granular/firmware/hardware.hpp"

namespace granular::firmware {

class WatchdogSupervisor {
 public:
  /// adc_timeout_us > 0.
  WatchdogSupervisor(Watchdog& watchdog, std::uint32_t adc_timeout_us)
      : watchdog_(watchdog), adc_timeout_us_(adc_timeout_us > 0 ? adc_timeout_us : 50'000) {}

  void start(std::uint64_t now_us) {
    start_us_ = now_us;
    last_adc_us_ = now_us;
  }
  /// Called for every ADC sample.
  void adc_alive(std::uint64_t now_us) { last_adc_us_ = now_us; }
  /// True if the ADC is fresh.
  [[nodiscard]] bool healthy(std::uint64_t now_us) const {
    return now_us - last_adc_us_ <= adc_timeout_us_;
  }
  /// Feeds the watchdog if healthy; otherwise withholds it and counts (only increases).
  /// Returns whether it fed.
  bool feed_if_healthy(std::uint64_t now_us) {
    if (healthy(now_us)) {
      watchdog_.feed();
      return true;
    }
    if (withheld_ < 0xFFFFFFFFU) ++withheld_;
    return false;
  }
  [[nodiscard]] std::uint32_t feeds_withheld() const { return withheld_; }

 private:
  Watchdog& watchdog_;
  std::uint32_t adc_timeout_us_;
  std::uint64_t start_us_ = 0;
  std::uint64_t last_adc_us_ = 0;
  std::uint32_t withheld_ = 0;
};

}  // namespace granular::firmware
