// The persistent calibration page: CRC-32 check value, round trip, and every corruption
// falling back to defaults with its reason.
#include <cstdint>
#include <cstring>

#include "fwtest/fwtest.hpp"
#include "granular/firmware/calibration_store.hpp"
#include "granular/firmware/crc32.hpp"

using namespace granular::firmware;

namespace {

struct RamPage final : NonVolatileStorage {
  std::uint8_t bytes[64];
  bool fail_writes = false;
  RamPage() { std::memset(bytes, 0xFF, sizeof bytes); }
  [[nodiscard]] std::size_t size_bytes() const override { return sizeof bytes; }
  bool read(std::uint8_t* d, std::size_t n) const override {
    if (n > sizeof bytes) return false;
    std::memcpy(d, bytes, n);
    return true;
  }
  bool erase_and_write(const std::uint8_t* s, std::size_t n) override {
    if (n > sizeof bytes || fail_writes) return false;
    std::memset(bytes, 0xFF, sizeof bytes);
    std::memcpy(bytes, s, n);
    return true;
  }
};

PersistentCalibration sample() {
  PersistentCalibration c;
  c.scale.offset_counts = -123456;
  c.scale.gain_mg_per_count = 0.00731F;
  c.pan_natural_hz = 3.1F;
  c.pan_damping = 0.22F;
  c.low_pass_corner_hz = 8.0F;
  return c;
}

}  // namespace

FW_TEST(Crc32, StandardCheckValue) {
  const char* text = "123456789";
  FW_EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(text), 9), 0xCBF43926U);
  FW_EXPECT_EQ(crc32(nullptr, 0), 0x00000000U);
}

FW_TEST(CalibrationStore, RoundTripThroughStorage) {
  RamPage page;
  FW_ASSERT_TRUE(save_calibration(page, sample()));
  const CalibrationLoad load = load_calibration(page);
  FW_EXPECT_EQ(load.status, CalibrationLoadStatus::ok);
  FW_EXPECT_TRUE(load.calibration == sample());
  // Layout is fixed: magic little-endian at byte 0, version at 4.
  FW_EXPECT_EQ(page.bytes[0], 0x47);
  FW_EXPECT_EQ(page.bytes[4], kCalibrationVersion);
}

FW_TEST(CalibrationStore, BlankPageLoadsDefaults) {
  RamPage page;
  const CalibrationLoad load = load_calibration(page);
  FW_EXPECT_EQ(load.status, CalibrationLoadStatus::blank);
  FW_EXPECT_TRUE(load.calibration == PersistentCalibration{});
}

FW_TEST(CalibrationStore, EveryCorruptionFallsBackToDefaultsWithItsReason) {
  RamPage page;
  FW_ASSERT_TRUE(save_calibration(page, sample()));
  // Any single flipped bit in the payload or the CRC is caught.
  for (std::size_t byte = 8; byte < kCalibrationPageBytes; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      page.bytes[byte] ^= static_cast<std::uint8_t>(1U << bit);
      const CalibrationLoad load = load_calibration(page);
      FW_EXPECT_EQ(load.status, CalibrationLoadStatus::bad_crc);
      FW_EXPECT_TRUE(load.calibration == PersistentCalibration{});
      page.bytes[byte] ^= static_cast<std::uint8_t>(1U << bit);
    }
  }
  page.bytes[1] ^= 0x10;
  FW_EXPECT_EQ(load_calibration(page).status, CalibrationLoadStatus::bad_magic);
  page.bytes[1] ^= 0x10;
  page.bytes[4] = 3;
  FW_EXPECT_EQ(load_calibration(page).status, CalibrationLoadStatus::bad_version);
}

FW_TEST(CalibrationStore, TheDateRoundTripsAndAVersion1PageStillLoads) {
  PersistentCalibration c = sample();
  c.calibration_date_days = 20'807;  // 2026-12-20
  RamPage page;
  FW_ASSERT_TRUE(save_calibration(page, c));
  FW_EXPECT_EQ(load_calibration(page).calibration.calibration_date_days, 20'807);
  // The same values in a version-1 page (32 bytes, CRC at 28): loads, without a date.
  page.bytes[4] = 1;
  page.bytes[6] = 32;
  const std::uint32_t crc = crc32(page.bytes, 28);
  for (int i = 0; i < 4; ++i) page.bytes[28 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  const CalibrationLoad v1 = load_calibration(page);
  FW_EXPECT_EQ(v1.status, CalibrationLoadStatus::ok);
  FW_EXPECT_EQ(v1.calibration.calibration_date_days, 0);
  FW_EXPECT_TRUE(v1.calibration.scale.gain_mg_per_count == c.scale.gain_mg_per_count);
}

FW_TEST(CalibrationStore, ValidCrcButOutOfRangeValuesAreRefused) {
  PersistentCalibration c = sample();
  c.pan_damping = 3.0F;  // impossible: encode anyway (the page layer writes what it gets)
  std::uint8_t bytes[kCalibrationPageBytes];
  encode_calibration(c, bytes);
  const CalibrationLoad load = decode_calibration(bytes);
  FW_EXPECT_EQ(load.status, CalibrationLoadStatus::invalid_values);
  FW_EXPECT_TRUE(load.calibration == PersistentCalibration{});
  RamPage page;
  FW_EXPECT_FALSE(save_calibration(page, c));  // refused before writing
}

FW_TEST(CalibrationStore, WriteFailureIsReported) {
  RamPage page;
  page.fail_writes = true;
  FW_EXPECT_FALSE(save_calibration(page, sample()));
}
