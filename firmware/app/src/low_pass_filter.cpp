#include "granular/firmware/low_pass_filter.hpp"

#include <cmath>
#include <numbers>

namespace granular::firmware {
namespace {
constexpr float kSqrt2 = 1.41421356237F;
}  // namespace

bool ButterworthLowPass::configure(float corner_hz, float sample_rate_hz) {
  if (!std::isfinite(corner_hz) || !std::isfinite(sample_rate_hz) || corner_hz <= 0.0F ||
      sample_rate_hz <= 0.0F || corner_hz >= 0.45F * sample_rate_hz) {
    return false;
  }
  // pre-warped analogue corner
  const float k = std::tan(std::numbers::pi_v<float> * corner_hz / sample_rate_hz);
  const float k2 = k * k;
  const float norm = 1.0F / (1.0F + kSqrt2 * k + k2);
  a1_ = 2.0F * (k2 - 1.0F) * norm;
  a2_ = (1.0F - kSqrt2 * k + k2) * norm;
  // b0 = b2 = (1 + a1 + a2) / 4 from the rounded a's (summed in double, exact): the DC gain
  // is then 1 to within one rounding, where deriving b0 = k^2 norm separately would leave
  // an error of ~1e-5 (the poles are close to 1, so 1 + a1 + a2 is small).
  b0_ = static_cast<float>((1.0 + static_cast<double>(a1_) + static_cast<double>(a2_)) / 4.0);
  b1_ = 2.0F * b0_;
  b2_ = b0_;
  corner_hz_ = corner_hz;
  initialised_ = false;
  return true;
}

float ButterworthLowPass::group_delay_s() const {
  return corner_hz_ > 0.0F ? kSqrt2 / (2.0F * std::numbers::pi_v<float> * corner_hz_) : 0.0F;
}

float ButterworthLowPass::filter(float input) {
  if (!std::isfinite(input)) return output_;
  if (!initialised_) {
    anchor_ = input;  // steady state at the first sample: all deviations zero
    s1_ = 0.0F;
    s2_ = 0.0F;
    output_ = input;
    initialised_ = true;
    return output_;
  }
  const float x = input - anchor_;
  float y = b0_ * x + s1_;
  s1_ = b1_ * x - a1_ * y + s2_;
  s2_ = b2_ * x - a2_ * y;
  output_ = anchor_ + y;
  if (std::fabs(y) > kReanchorMg) {
    // Move the anchor to the output. The filter is linear with DC gain 1, so shifting the
    // input and output by d shifts the DF2T states by d (1 - b0) and d (b2 - a2).
    anchor_ += y;
    s1_ -= y * (1.0F - b0_);
    s2_ -= y * (b2_ - a2_);
  }
  return output_;
}

}  // namespace granular::firmware
