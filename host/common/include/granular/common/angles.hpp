#pragma once
// Angles: pi, and degrees to radians and back, for everything on the host side (host/, hil/,
// bench/, tests/). The firmware and shared/ are freestanding and use std::numbers there.
//
// Floating point: a * (pi / 180), a * pi / 180 and a / (180 / pi) are not always the same
// double. Results must stay bit-identical at the same seeds, so each conversion below says
// exactly what it computes, and code that used one rounding keeps that one:
//   deg_to_rad(a)        = a * (pi / 180)   (a constant factor, rounded once)
//   rad_to_deg(a)        = a / (pi / 180)   (the same factor, divided: the exact inverse
//                                            operation of deg_to_rad)
//   deg_to_rad_stepwise(a) = a * pi / 180   (left to right, rounded twice)
//   rad_to_deg_stepwise(a) = a * 180 / pi   (left to right, rounded twice)
//   kDegPerRad           = 180 / pi         (the factor for a * (180 / pi))
// New code uses deg_to_rad and rad_to_deg.
#include <numbers>

namespace granular {

/// pi (std::numbers::pi, the double nearest to it).
inline constexpr double pi = std::numbers::pi;
/// Radians per degree, pi / 180 rounded once.
inline constexpr double kRadPerDeg = pi / 180.0;
/// Degrees per radian, 180 / pi rounded once.
inline constexpr double kDegPerRad = 180.0 / pi;

/// Radians in `angle_deg`: angle_deg * kRadPerDeg. Never fails (NaN and inf pass through).
[[nodiscard]] constexpr double deg_to_rad(double angle_deg) {
  return angle_deg * kRadPerDeg;
}
/// Degrees in `angle_rad`: angle_rad / kRadPerDeg (so rad_to_deg(deg_to_rad(a)) == a for
/// most a, within an ulp always). Never fails.
[[nodiscard]] constexpr double rad_to_deg(double angle_rad) {
  return angle_rad / kRadPerDeg;
}
/// Radians in `angle_deg` computed as (angle_deg * pi) / 180: the rounding of call sites
/// written that way, kept so that their results do not change. Never fails.
[[nodiscard]] constexpr double deg_to_rad_stepwise(double angle_deg) {
  return angle_deg * pi / 180.0;
}
/// Degrees in `angle_rad` computed as (angle_rad * 180) / pi (see deg_to_rad_stepwise).
[[nodiscard]] constexpr double rad_to_deg_stepwise(double angle_rad) {
  return angle_rad * 180.0 / pi;
}

}  // namespace granular
