#pragma once
// The persistent calibration page: offset, gain and the pan's identified dynamics, with a
// magic number, a layout version and a CRC-32. Little-endian, byte by byte (no struct
// punning), so the layout is the same on every board:
//   0  u32 magic 'GRCL' (0x4C435247)     4  u16 version (kCalibrationVersion)  6 u16 length (36)
//   8  i32 offset_counts                 12 f32 gain_mg_per_count
//   16 f32 pan_natural_hz                20 f32 pan_damping
//   24 f32 low_pass_corner_hz            28 u16 calibration_date_days (since 1970-01-01; 0: none)
//   30 u16 reserved (0)                  32 u32 CRC-32 of bytes 0..31
// A version-1 page (32 bytes: no date, CRC-32 at 28) still loads, with no date.
// An erased page (all 0xFF), a wrong magic, version or length, a bad CRC, or values that
// fail validation all load as defaults with a reason the application reports at boot.
#include <cstddef>
#include <cstdint>

#include "granular/firmware/calibration.hpp"
#include "granular/firmware/hardware.hpp"

namespace granular::firmware {

inline constexpr std::uint32_t kCalibrationMagic = 0x4C435247U;
inline constexpr std::uint16_t kCalibrationVersion = 2;
inline constexpr std::size_t kCalibrationPageBytes = 36;
inline constexpr std::size_t kCalibrationPageBytesV1 = 32;

struct PersistentCalibration {
  Calibration scale{};
  float pan_natural_hz = 2.5F;
  float pan_damping = 0.3F;
  float low_pass_corner_hz = 10.0F;
  /// The day of the last two-point calibration, days since 1970-01-01 (0: not recorded).
  std::uint16_t calibration_date_days = 0;

  friend bool operator==(const PersistentCalibration&, const PersistentCalibration&) = default;
};

enum class CalibrationLoadStatus : std::uint8_t {
  ok = 0,
  blank,  ///< erased page: never calibrated
  bad_magic,
  bad_version,
  bad_crc,
  invalid_values,  ///< CRC fine but a value is out of range
  read_error,
};

struct CalibrationLoad {
  PersistentCalibration calibration{};  ///< the page's values, or the defaults on failure
  CalibrationLoadStatus status = CalibrationLoadStatus::blank;
};

/// Serialises `c` into exactly kCalibrationPageBytes bytes.
void encode_calibration(const PersistentCalibration& c,
                        std::uint8_t (&page)[kCalibrationPageBytes]);
/// Parses a page; defaults with the reason on any failure. Never fails otherwise.
CalibrationLoad decode_calibration(const std::uint8_t (&page)[kCalibrationPageBytes]);

/// Reads and decodes the page from `storage` (read_error if it is smaller than the page).
CalibrationLoad load_calibration(const NonVolatileStorage& storage);
/// Encodes and writes; reads back and compares. False on any failure.
bool save_calibration(NonVolatileStorage& storage, const PersistentCalibration& c);

}  // namespace granular::firmware
