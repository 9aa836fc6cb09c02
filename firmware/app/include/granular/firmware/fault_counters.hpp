#pragma once
// Every fault of the board is a counter that only increases (saturating at 2^32 - 1) and
// is reported over CAN; nothing is logged.
#include <cstdint>

namespace granular::firmware {

struct FaultCounters {
  std::uint32_t adc_timeouts = 0;         ///< the ADC stopped delivering samples
  std::uint32_t adc_out_of_range = 0;     ///< a sample outside the 24-bit range (ignored)
  std::uint32_t heartbeat_timeouts = 0;   ///< host heartbeat missing: failsafe tripped
  std::uint32_t thermal_cutoffs = 0;      ///< motor cut by the running thermal check
  std::uint32_t commands_refused = 0;     ///< any command answered with a non-ok result
  std::uint32_t can_malformed = 0;        ///< a known id with a wrong length or bad field
  std::uint32_t can_unknown = 0;          ///< an id this node does not handle
  std::uint32_t can_bus_off = 0;          ///< entries into bus-off
  std::uint32_t can_tx_dropped = 0;       ///< frames the transmitter refused
  std::uint32_t calibration_invalid = 0;  ///< the calibration page failed to load at boot
  std::uint32_t calibration_write_failed = 0;
  std::uint32_t watchdog_withheld = 0;  ///< polls where the watchdog was not fed
};

/// Increments a counter, saturating.
inline void count_fault(std::uint32_t& counter) {
  if (counter < 0xFFFFFFFFU) ++counter;
}

}  // namespace granular::firmware
