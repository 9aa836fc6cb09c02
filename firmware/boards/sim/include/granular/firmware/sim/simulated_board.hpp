#pragma once
// The simulated end-effector board: the real firmware application compiled for Linux
// against simulated hardware (ADC fed by an AdcSampleSource, PWM, CAN queues, watchdog,
// one flash page). The HIL rig's simulated MCU runs exactly this; it depends on shared/
// and the firmware application only. Single-threaded: call it from one thread.
//
// Time is given by the caller: run_until(now_us) performs every ADC conversion (1 kHz by
// default, at multiples of adc_period_us), the application's poll at each sample and at
// every deadline it asks for (pulse edges, failsafe, telemetry), in time order, up to now.
// Frames delivered are handled at the board's current time (the last run_until time).
#include <array>
#include <cstdint>
#include <optional>

#include "granular/firmware/application.hpp"
#include "granular/firmware/can_node.hpp"
#include "granular/firmware/sim/adc_sample_source.hpp"
#include "granular/protocol/can_frame.hpp"

namespace granular::firmware::sim {

struct SimulatedBoardOptions {
  std::uint32_t adc_period_us = 1000;
  ApplicationConfig application{};  ///< node_id is overridden by the constructor argument
  std::uint32_t watchdog_timeout_us = 100'000;
  std::size_t transmit_queue_frames = 512;  ///< at most kMaxTransmitQueue
};

class SimulatedBoard {
 public:
  static constexpr std::size_t kMaxTransmitQueue = 1024;
  static constexpr std::size_t kFlashPageBytes = 2048;

  /// `adc` must outlive the board. The board boots (power-on reset) at t = 0.
  SimulatedBoard(AdcSampleSource& adc, std::uint8_t node_id,
                 const SimulatedBoardOptions& options = SimulatedBoardOptions{});
  SimulatedBoard(const SimulatedBoard&) = delete;
  SimulatedBoard& operator=(const SimulatedBoard&) = delete;

  /// Runs the board up to now_us (no-op if now_us is not after the board's time).
  void run_until(std::uint64_t now_us);
  /// A frame from the bus, handled now. Ignored (not counted) while the board is bus-off,
  /// as a real controller would not receive it either.
  void deliver(const protocol::CanFrame& frame);
  /// The oldest frame the board sent that nobody has taken yet; false if none.
  bool pop_transmit(protocol::CanFrame& frame);
  /// What the vibration motor gets now, 0..1.
  [[nodiscard]] float pwm_duty() const { return pwm_.duty; }
  [[nodiscard]] std::uint64_t now_us() const { return now_us_; }

  [[nodiscard]] Application& application() { return *application_; }
  [[nodiscard]] const Application& application() const { return *application_; }

  // --- fault injection for tests and the rig ---
  /// Puts the controller into bus-off (frames neither sent nor received) until the
  /// application asks for recovery; recovery then takes recovery_us of bus idle.
  void force_bus_off(std::uint32_t recovery_us = 1'500);
  [[nodiscard]] bool bus_off() const { return can_.bus_off_flag; }
  /// Stops (or resumes) ADC conversions: the watchdog policy then withholds feeding.
  void set_adc_stalled(bool stalled) { adc_stalled_ = stalled; }
  /// The flash page, to corrupt or inspect; it survives watchdog resets.
  [[nodiscard]] std::array<std::uint8_t, kFlashPageBytes>& flash_page() { return flash_.bytes; }
  /// Resets the MCU as after `cause` (the application restarts, flash is kept).
  void reset(ResetCause cause);
  [[nodiscard]] std::uint32_t resets() const { return resets_; }
  /// Frames dropped because nobody popped them and the queue was full.
  [[nodiscard]] std::uint32_t transmit_overflows() const { return can_.overflows; }

 private:
  struct Pwm final : PwmOutput {
    void set_duty(float d) override { duty = d; }
    float duty = 0.0F;
  };
  struct Can final : CanTransmitter {
    bool transmit(const protocol::CanFrame& frame) override;
    [[nodiscard]] bool bus_off() const override { return bus_off_flag; }
    void request_bus_off_recovery() override { recovery_requested = true; }
    std::array<protocol::CanFrame, kMaxTransmitQueue> queue{};
    std::size_t capacity = 512, head = 0, size = 0;
    bool bus_off_flag = false, recovery_requested = false;
    std::uint64_t recovery_done_us = 0;
    std::uint32_t recovery_us = 1'500;
    std::uint32_t overflows = 0;
  };
  struct Dog final : Watchdog {
    void feed() override { fed = true; }
    bool fed = false;
  };
  struct Flash final : NonVolatileStorage {
    Flash() { bytes.fill(0xFF); }
    [[nodiscard]] std::size_t size_bytes() const override { return bytes.size(); }
    bool read(std::uint8_t* destination, std::size_t length) const override;
    bool erase_and_write(const std::uint8_t* source, std::size_t length) override;
    std::array<std::uint8_t, kFlashPageBytes> bytes{};
  };

  void boot(ResetCause cause);
  void step(std::uint64_t t_us);

  AdcSampleSource& adc_;
  SimulatedBoardOptions options_;
  Pwm pwm_;
  Can can_;
  Dog dog_;
  Flash flash_;
  std::optional<Application> application_;
  std::optional<CanNode> node_;
  std::uint64_t now_us_ = 0;
  std::uint64_t next_adc_us_ = 0;
  std::uint64_t last_feed_us_ = 0;
  bool adc_stalled_ = false;
  std::uint32_t resets_ = 0;
};

}  // namespace granular::firmware::sim
