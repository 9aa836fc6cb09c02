#include "granular/supervisor/fine_tuner.hpp"

#include <algorithm>
#include <optional>

namespace granular::supervisor {

FineTuner::FineTuner(const SupervisorSettings& settings, double start_tilt_deg, double tolerance_mg)
    : settings_(settings),
      tilt_deg_(
          std::clamp(start_tilt_deg, settings.shake_tilt_min_deg, settings.shake_tilt_max_deg)),
      tolerance_mg_(tolerance_mg) {}

double FineTuner::aim_mg(double excess_mg) const {
  return std::clamp(settings_.shake_aim_fraction_of_excess * excess_mg, settings_.shake_min_aim_mg,
                    settings_.shake_max_removal_mg);
}

ShakeCommand FineTuner::next(double excess_mg) const {
  const SupervisorSettings& s = settings_;
  double fraction = 1.0;
  if (full_hold_removal_mg_ && *full_hold_removal_mg_ > 0.0) {
    // The room above the re-scoop line; a shake expected to take more than its share of it
    // is held for less time (what falls grows about with the hold).
    const double room_mg = excess_mg + s.low_fraction_of_tolerance * tolerance_mg_;
    fraction = std::clamp(s.shake_room_fraction * room_mg / *full_hold_removal_mg_,
                          s.shake_min_hold_fraction, 1.0);
  }
  const auto hold = std::chrono::duration_cast<Nanoseconds>(s.shake_hold * fraction);
  return ShakeCommand{tilt_deg_, s.shake_duty, hold};
}

void FineTuner::observe(double excess_before_mg, double removed_mg, const ShakeCommand& command) {
  const double aim = aim_mg(excess_before_mg);
  const double step = settings_.shake_tilt_step_deg;
  const SupervisorSettings& s = settings_;
  if (removed_mg > 0.0 && command.hold.count() > 0)
    full_hold_removal_mg_ = removed_mg * std::chrono::duration<double>(s.shake_hold).count() /
                            std::chrono::duration<double>(command.hold).count();
  if (removed_mg > excess_before_mg + s.shake_too_much_fraction_of_tolerance * tolerance_mg_ ||
      removed_mg > s.shake_too_much_fraction_of_aim * aim) {
    tilt_deg_ -= step;  // too much fell: back off
  } else if (removed_mg < s.shake_nothing_fraction_of_aim * aim) {
    tilt_deg_ += step;  // nothing to speak of fell: tilt further
  } else if (removed_mg < s.shake_little_fraction_of_aim * aim) {
    tilt_deg_ += s.shake_little_step_fraction * step;
  }
  tilt_deg_ = std::clamp(tilt_deg_, settings_.shake_tilt_min_deg, settings_.shake_tilt_max_deg);
}

double first_shake_tilt_deg(const std::vector<store::TrialRecord>& shakes, double inscoop_mg,
                            const SupervisorSettings& settings) {
  const double band = settings.shake_load_band_factor;
  // Where the material starts to flow depends on the load (a fuller scoop flows at a lower
  // tilt): the least tilt among the latest shakes at a similar load that made it flow, a
  // little under it.
  std::optional<double> onset_deg;
  int found = 0, looked = 0;
  for (auto it = shakes.rbegin(); it != shakes.rend() && looked < settings.timing_window_trials &&
                                  found < settings.shake_onset_samples;
       ++it, ++looked) {
    const auto* shake = it->get_if<store::ShakeTrial>();
    if (!shake || shake->removed_mg < settings.shake_flow_min_removal_mg ||
        shake->removed_mg > settings.shake_max_removal_mg ||
        shake->inscoop_mg > inscoop_mg * band || shake->inscoop_mg * band < inscoop_mg)
      continue;
    onset_deg = onset_deg ? std::min(*onset_deg, shake->tilt_deg) : shake->tilt_deg;
    ++found;
  }
  if (onset_deg) return *onset_deg - settings.shake_onset_steps_back * settings.shake_tilt_step_deg;
  // None at this load: the latest shake that removed anything, a few steps under it.
  for (auto it = shakes.rbegin(); it != shakes.rend(); ++it) {
    const auto* shake = it->get_if<store::ShakeTrial>();
    if (shake && shake->removed_mg >= settings.shake_remembered_min_removal_mg &&
        shake->removed_mg <= settings.shake_max_removal_mg)
      return shake->tilt_deg - settings.shake_remembered_steps_back * settings.shake_tilt_step_deg;
  }
  return settings.shake_tilt_start_deg;
}

}  // namespace granular::supervisor
