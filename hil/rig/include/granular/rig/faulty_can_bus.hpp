#pragma once
// A fault-injecting CanBus decorator: wraps one member's endpoint of a bus and damages the
// frames it sends and receives. Seeded, deterministic for a given sequence of calls. Used
// by the reliability tests (around the host's endpoint, in one process) and by the rig's
// MCU process (around the board's endpoint: `granular-rig-mcu --can-drop ...`).
//
// Faults, each drawn independently per frame and per direction:
//   drop:      the frame is lost (a frame damaged on the wire fails CAN's CRC and the
//              receivers discard it, so bit corruption ends the same way)
//   truncate:  the frame arrives with a shorter data length (a malformed frame the
//              receiver must refuse and count)
//   duplicate: the frame arrives twice (a retransmission after a lost acknowledge slot)
//   delay:     with probability delay_probability the frame is held between delay_min
//              and delay_max; frames keep their order per direction (CAN never reorders
//              one sender's frames), so frames behind a held one wait for it
//   silent:    nothing this member sends reaches the bus (a member that hangs)
//   bus_off:   send() fails, nothing is received and status() says bus_off
// Held frames are released by receive() (both directions) and by send(); call pump() when
// neither runs for a while.
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "granular/can/can_bus.hpp"
#include "granular/common/clock.hpp"

namespace granular::rig {

struct CanFaults {
  double drop = 0, truncate = 0, duplicate = 0;  ///< probabilities per frame, [0, 1]
  double delay_probability = 1.0;                ///< of holding a frame when delay_max > 0
  Nanoseconds delay_min{0}, delay_max{0};
  bool silent = false;
  bool bus_off = false;
};

class FaultyCanBus final : public can::CanBus {
 public:
  /// `inner` and `clock` must outlive the decorator.
  FaultyCanBus(can::CanBus& inner, const Clock& clock, std::uint64_t seed);

  CanFaults faults;  ///< change at any time
  /// What was done to frames so far (both directions).
  std::uint64_t dropped = 0, truncated = 0, duplicated = 0, delayed = 0;
  std::uint64_t swallowed = 0;     ///< sent while silent
  std::uint64_t lost_bus_off = 0;  ///< received or refused while bus_off

  /// Damages `frame` and queues it on the inner bus (now or when its delay is over).
  /// False while bus_off; true otherwise (a dropped frame was "sent" as far as the sender
  /// can tell).
  bool send(const protocol::CanFrame& frame) override;
  /// The next received frame whose delay is over, after damaging what the inner bus had.
  [[nodiscard]] std::optional<protocol::CanFrame> receive() override;
  /// Releases the held outgoing frames that are due.
  void pump();
  [[nodiscard]] can::BusStatus status() const override;
  [[nodiscard]] std::string name() const override { return "faulty(" + inner_.name() + ")"; }

 private:
  struct Held {
    Nanoseconds at;
    protocol::CanFrame frame;
  };
  bool chance(double p);
  void hold(std::deque<Held>& queue, const protocol::CanFrame& frame);
  std::vector<protocol::CanFrame> mutate(const protocol::CanFrame& frame);

  can::CanBus& inner_;
  const Clock& clock_;
  std::mt19937_64 rng_;
  std::deque<Held> incoming_, outgoing_;
};

}  // namespace granular::rig
