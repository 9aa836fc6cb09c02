#include "granular/firmware/calibration.hpp"

#include <cmath>

namespace granular::firmware {

bool Calibration::valid() const {
  const float g = std::fabs(gain_mg_per_count);
  return std::isfinite(gain_mg_per_count) && g >= 1e-6F && g <= 1e3F;
}

}  // namespace granular::firmware
