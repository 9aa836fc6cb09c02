#pragma once
// Fine tuning by closed-loop shaking: chooses each shake's tilt from the scale's feedback.
//
// A shake tilts the level scoop over the source and vibrates it; the tilt sets how much
// falls. The tuner aims each shake at removing part of the remaining excess (never more than
// would take the scoop under target - tolerance) and moves the tilt by one step after each
// shake: up when almost nothing fell, down when too much did. Material-agnostic: it finds
// the tilt of the present material and fill level by feedback. Both strategies use it.
//
// Near the target a shake is made shorter (its hold, down to shake_min_hold_fraction of
// shake_hold) so that what it is expected to remove, by the last shake's removal per unit of
// hold, stays within shake_room_fraction of the room left above the re-scoop line (target -
// low_fraction_of_tolerance x tolerance): at a tight tolerance the last shakes are small.
#include <optional>

#include <vector>

#include "granular/store/records.hpp"
#include "granular/supervisor/settings.hpp"

namespace granular::supervisor {

struct ShakeCommand {
  double tilt_deg = 0.0;
  double duty_0_1 = 0.0;
  Nanoseconds hold{0};
};

class FineTuner {
 public:
  /// `start_tilt_deg` is clamped to the settings' tilt range; `tolerance_mg` is the
  /// dispense's (> 0).
  FineTuner(const SupervisorSettings& settings, double start_tilt_deg, double tolerance_mg);
  /// The next shake for `excess_mg` (in-scoop minus target, > 0).
  [[nodiscard]] ShakeCommand next(double excess_mg) const;
  /// Feedback: the last shake, `command` at `excess_before_mg`, removed `removed_mg`.
  void observe(double excess_before_mg, double removed_mg, const ShakeCommand& command);
  [[nodiscard]] double tilt_deg() const { return tilt_deg_; }
  /// What a shake at `excess_mg` aims to remove.
  [[nodiscard]] double aim_mg(double excess_mg) const;

 private:
  SupervisorSettings settings_;
  double tilt_deg_;
  double tolerance_mg_;
  /// What the last shake that removed anything would have removed at the full hold, mg
  /// (empty before one did).
  std::optional<double> full_hold_removal_mg_;
};

/// The first shake's tilt for a load of `inscoop_mg`, from a store's shakes (oldest first):
/// the least tilt among the latest settings.shake_onset_samples that made the material flow
/// at a similar load, shake_onset_steps_back steps under it; without any, the latest shake
/// that removed anything, shake_remembered_steps_back steps under it; without shakes,
/// shake_tilt_start_deg (SupervisorSettings documents each).
[[nodiscard]] double first_shake_tilt_deg(const std::vector<store::TrialRecord>& shakes,
                                          double inscoop_mg, const SupervisorSettings& settings);

}  // namespace granular::supervisor
