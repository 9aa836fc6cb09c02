#include "granular/firmware/calibration_store.hpp"

#include <cmath>
#include <cstring>

#include "granular/firmware/crc32.hpp"

namespace granular::firmware {
namespace {

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
void put_f32(std::uint8_t* p, float f) {
  std::uint32_t v = 0;
  std::memcpy(&v, &f, sizeof v);
  put_u32(p, v);
}
float get_f32(const std::uint8_t* p) {
  const std::uint32_t v = get_u32(p);
  float f = 0.0F;
  std::memcpy(&f, &v, sizeof f);
  return f;
}

bool values_valid(const PersistentCalibration& c) {
  return c.scale.valid() && std::isfinite(c.pan_natural_hz) && c.pan_natural_hz >= 0.1F &&
         c.pan_natural_hz <= 50.0F && std::isfinite(c.pan_damping) && c.pan_damping >= 0.02F &&
         c.pan_damping <= 0.95F && std::isfinite(c.low_pass_corner_hz) &&
         c.low_pass_corner_hz > 0.0F && c.low_pass_corner_hz <= 200.0F;
}

}  // namespace

void encode_calibration(const PersistentCalibration& c,
                        std::uint8_t (&page)[kCalibrationPageBytes]) {
  put_u32(page + 0, kCalibrationMagic);
  page[4] = static_cast<std::uint8_t>(kCalibrationVersion & 0xFFU);
  page[5] = static_cast<std::uint8_t>(kCalibrationVersion >> 8);
  page[6] = static_cast<std::uint8_t>(kCalibrationPageBytes);
  page[7] = 0;
  put_u32(page + 8, static_cast<std::uint32_t>(c.scale.offset_counts));
  put_f32(page + 12, c.scale.gain_mg_per_count);
  put_f32(page + 16, c.pan_natural_hz);
  put_f32(page + 20, c.pan_damping);
  put_f32(page + 24, c.low_pass_corner_hz);
  page[28] = static_cast<std::uint8_t>(c.calibration_date_days & 0xFFU);
  page[29] = static_cast<std::uint8_t>(c.calibration_date_days >> 8);
  page[30] = 0;
  page[31] = 0;
  put_u32(page + 32, crc32(page, 32));
}

CalibrationLoad decode_calibration(const std::uint8_t (&page)[kCalibrationPageBytes]) {
  CalibrationLoad result;
  bool erased = true;
  for (std::uint8_t b : page) erased = erased && b == 0xFFU;
  if (erased) {
    result.status = CalibrationLoadStatus::blank;
    return result;
  }
  if (get_u32(page) != kCalibrationMagic) {
    result.status = CalibrationLoadStatus::bad_magic;
    return result;
  }
  const auto version = static_cast<std::uint16_t>(page[4] | (page[5] << 8));
  const auto length = static_cast<std::uint16_t>(page[6] | (page[7] << 8));
  const bool v1 = version == 1 && length == kCalibrationPageBytesV1;
  if (!v1 && (version != kCalibrationVersion || length != kCalibrationPageBytes)) {
    result.status = CalibrationLoadStatus::bad_version;
    return result;
  }
  const std::size_t crc_at = v1 ? 28U : 32U;
  if (get_u32(page + crc_at) != crc32(page, crc_at)) {
    result.status = CalibrationLoadStatus::bad_crc;
    return result;
  }
  PersistentCalibration c;
  c.scale.offset_counts = static_cast<std::int32_t>(get_u32(page + 8));
  c.scale.gain_mg_per_count = get_f32(page + 12);
  c.pan_natural_hz = get_f32(page + 16);
  c.pan_damping = get_f32(page + 20);
  c.low_pass_corner_hz = get_f32(page + 24);
  if (!v1) c.calibration_date_days = static_cast<std::uint16_t>(page[28] | (page[29] << 8));
  if (!values_valid(c)) {
    result.status = CalibrationLoadStatus::invalid_values;
    return result;
  }
  result.calibration = c;
  result.status = CalibrationLoadStatus::ok;
  return result;
}

CalibrationLoad load_calibration(const NonVolatileStorage& storage) {
  std::uint8_t page[kCalibrationPageBytes] = {};
  if (storage.size_bytes() < kCalibrationPageBytes || !storage.read(page, kCalibrationPageBytes)) {
    CalibrationLoad r;
    r.status = CalibrationLoadStatus::read_error;
    return r;
  }
  return decode_calibration(page);
}

bool save_calibration(NonVolatileStorage& storage, const PersistentCalibration& c) {
  if (!values_valid(c) || storage.size_bytes() < kCalibrationPageBytes) return false;
  std::uint8_t page[kCalibrationPageBytes] = {};
  encode_calibration(c, page);
  if (!storage.erase_and_write(page, kCalibrationPageBytes)) return false;
  std::uint8_t back[kCalibrationPageBytes] = {};
  if (!storage.read(back, kCalibrationPageBytes)) return false;
  return std::memcmp(page, back, kCalibrationPageBytes) == 0;
}

}  // namespace granular::firmware
