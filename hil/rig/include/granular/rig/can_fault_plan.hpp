#pragma once
// The CAN faults the rig's MCU process injects on its own endpoint of the bus, between the
// host and the firmware (`granular rig up --can-drop 0.03 ...`, passed on to
// `granular-rig-mcu`). Only the frames are damaged, as a bad cable, a noisy bus or a busy
// one would: the firmware and the host are untouched and see nothing but frames (the
// honesty rule, hil/rig/README.md). The MCU applies them with FaultyCanBus
// (faulty_can_bus.hpp) and counts and logs what it did.
#include <optional>
#include <string>
#include <vector>

#include "granular/common/cli_fwd.hpp"

namespace granular::rig {

struct CanFaultPlan {
  /// Probability per frame and direction of each fault, [0, 1].
  double drop = 0.0;       ///< lost (also what a frame corrupted on the wire becomes: CRC)
  double truncate = 0.0;   ///< arrives with a shorter data length (malformed)
  double duplicate = 0.0;  ///< arrives twice
  double delay = 0.0;      ///< held up to delay_ms (frames behind it wait: CAN keeps order)
  double delay_ms = 0.0;   ///< longest hold, (0, 10000] when delay > 0
  /// One bus-off of the board's controller: bus_off_at_s seconds after the MCU serves
  /// (none when unset), lasting bus_off_s (the bus stays disturbed, so recovery takes that long);
  /// the firmware sees a real bus-off (counted, recovered, reported).
  std::optional<double> bus_off_at_s;
  double bus_off_s = 1.0;
  unsigned long long seed = 1;  ///< of the fault draws

  /// True when any fault is asked for.
  [[nodiscard]] bool any() const;
  /// Throws granular::UsageError naming the option (`--can-drop` ...) for a value out of
  /// range or a delay probability without a delay (or the reverse).
  void validate() const;
  /// The command-line options of granular-rig-mcu (and `granular rig up`) for this plan;
  /// empty when none is asked for.
  [[nodiscard]] std::vector<std::string> to_args() const;
};

/// Adds the options --can-drop, --can-truncate, --can-duplicate, --can-delay,
/// --can-delay-ms, --can-bus-off-at-s, --can-bus-off-s and --can-fault-seed, writing into
/// `plan` (which must outlive `app`), each with its help text. Call plan.validate() after
/// parsing.
void add_can_fault_options(CLI::App& app, CanFaultPlan& plan);

}  // namespace granular::rig
