#pragma once
// The small hardware interfaces the application is written against. A board (STM32G474,
// QEMU mps2-an386, the simulated board) implements them; the application never includes a
// board's registers.
//
// The destructors are protected and non-virtual on purpose: the application never deletes
// a hardware object, and a virtual destructor would make the image link `operator delete`.
#include <cstddef>
#include <cstdint>

#include "granular/protocol/can_frame.hpp"

namespace granular::firmware {

/// Why the MCU last started; read by the board from its reset flags and reported at boot.
enum class ResetCause : std::uint8_t {
  power_on = 0,
  pin = 1,       ///< external reset pin (debugger, button)
  watchdog = 2,  ///< the independent watchdog expired: the main loop was unhealthy
  software = 3,  ///< a requested reset (SYSRESETREQ)
  brown_out = 4,
  unknown = 5,
};

/// The vibration motor's PWM output (timer channel driving the low-side MOSFET).
class PwmOutput {
 public:
  /// Sets the duty cycle now. Precondition: 0 <= duty_0_1 <= 1 (the pulse engine guarantees
  /// it). Safe from the main loop; takes effect at the next PWM period at the latest.
  virtual void set_duty(float duty_0_1) = 0;

 protected:
  ~PwmOutput() = default;
};

/// Frames to the bus. The board owns the transmit mailboxes / queue.
class CanTransmitter {
 public:
  /// Queues one frame. Returns false if the queue is full or the controller is bus-off
  /// (the frame is dropped; the application counts it).
  virtual bool transmit(const protocol::CanFrame& frame) = 0;
  /// True while the controller is bus-off (transmit error counter overflowed).
  [[nodiscard]] virtual bool bus_off() const = 0;
  /// Asks the controller to leave bus-off (it then waits for 128 x 11 recessive bits).
  virtual void request_bus_off_recovery() = 0;

 protected:
  ~CanTransmitter() = default;
};

/// The independent watchdog. Once started it cannot be stopped; not feeding it resets the MCU.
class Watchdog {
 public:
  virtual void feed() = 0;

 protected:
  ~Watchdog() = default;
};

/// One page of non-volatile storage (a flash page on the STM32G474) for the calibration.
class NonVolatileStorage {
 public:
  /// Size of the page in bytes.
  [[nodiscard]] virtual std::size_t size_bytes() const = 0;
  /// Copies `length` bytes from the page's start. Returns false if length > size_bytes().
  virtual bool read(std::uint8_t* destination, std::size_t length) const = 0;
  /// Erases the page and writes `length` bytes at its start. Returns false on a flash error
  /// or if length > size_bytes(). Blocks for the erase (milliseconds on real flash).
  virtual bool erase_and_write(const std::uint8_t* source, std::size_t length) = 0;

 protected:
  ~NonVolatileStorage() = default;
};

}  // namespace granular::firmware
