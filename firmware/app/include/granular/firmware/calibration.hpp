#pragma once
// Conversion of filtered ADC counts to milligrams: gross_mg = (counts - offset) * gain;
// net_mg = gross_mg - tare. Offset and gain are persistent (calibration page), the tare is
// not (it is set for each weighing and lost at reset).
#include <cstdint>

namespace granular::firmware {

struct Calibration {
  /// Counts with the empty pan (set by zero()).
  std::int32_t offset_counts = 0;
  /// Milligrams per count (set by the two-point calibration with a reference mass).
  /// Default 0.01 mg per count: a 24-bit ADC then spans +/-83 g at 0.01 mg resolution.
  float gain_mg_per_count = 0.01F;

  [[nodiscard]] float gross_mg(float counts) const {
    return (counts - static_cast<float>(offset_counts)) * gain_mg_per_count;
  }
  /// True if the gain is usable (finite, non-zero, within 1e-6..1e3 mg per count).
  [[nodiscard]] bool valid() const;

  friend bool operator==(const Calibration&, const Calibration&) = default;
};

/// Outcome of a calibration step (zero, span, tare).
enum class CalibrationResult : std::uint8_t {
  ok = 0,
  not_stable,        ///< the reading is not stable: refused, nothing changed
  invalid_argument,  ///< reference mass not positive/finite, or resulting gain unusable
};

}  // namespace granular::firmware
