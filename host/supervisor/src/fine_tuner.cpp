#include "granular/supervisor/fine_tuner.hpp"

#include <algorithm>

namespace granular::supervisor {

FineTuner::FineTuner(const SupervisorSettings& settings, double start_tilt_deg)
    : settings_(settings),
      tilt_deg_(
          std::clamp(start_tilt_deg, settings.shake_tilt_min_deg, settings.shake_tilt_max_deg)) {}

double FineTuner::aim_mg(double excess_mg) const {
  return std::clamp(settings_.shake_aim_fraction_of_excess * excess_mg, settings_.shake_min_aim_mg,
                    settings_.shake_max_removal_mg);
}

ShakeCommand FineTuner::next(double /*excess_mg*/) const {
  return ShakeCommand{tilt_deg_, settings_.shake_duty, settings_.shake_hold};
}

void FineTuner::observe(double excess_before_mg, double removed_mg, double tolerance_mg) {
  const double aim = aim_mg(excess_before_mg);
  const double step = settings_.shake_tilt_step_deg;
  const SupervisorSettings& s = settings_;
  if (removed_mg > excess_before_mg + s.shake_too_much_fraction_of_tolerance * tolerance_mg ||
      removed_mg > s.shake_too_much_fraction_of_aim * aim) {
    tilt_deg_ -= step;  // too much fell: back off
  } else if (removed_mg < s.shake_nothing_fraction_of_aim * aim) {
    tilt_deg_ += step;  // nothing to speak of fell: tilt further
  } else if (removed_mg < s.shake_little_fraction_of_aim * aim) {
    tilt_deg_ += s.shake_little_step_fraction * step;
  }
  tilt_deg_ = std::clamp(tilt_deg_, settings_.shake_tilt_min_deg, settings_.shake_tilt_max_deg);
}

}  // namespace granular::supervisor
