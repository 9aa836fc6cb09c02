#pragma once
// The material sitting in the scoop and its flow out over the lip.
//
// Onset: the contents start to flow when the tilt (lip down) exceeds
//   onset = onset_empty - (onset_empty - onset_full) * fill + consolidation_gain * c
//           - vibration_drop * drive,           fill = mass / capacity in [0, 1].
// Rate above the onset (mg/s):
//   k * m * (tilt - onset)^p * (1 + accel_gain * |angular accel|) * (1 + vib_gain * drive) * e
// with e a log-normal factor drawn once per pour episode (CV pour_noise_cv). Flow leaves in
// whole grains (Poisson count of grain_mass_mg grains per step). A level scoop under
// vibration consolidates (c -> 1, time constant consolidation_time_s / drive) and loses
// nothing; new material dilutes c. Beyond 100 deg tilt everything falls out.
#include <random>

#include "granular/world/height_field.hpp"
#include "granular/world/material.hpp"

namespace granular::world {

class ScoopContents {
 public:
  /// Throws std::invalid_argument unless capacity_mg > 0.
  ScoopContents(const MaterialPreset& material, double capacity_mg);

  [[nodiscard]] MassQuanta mass_quanta() const { return mass_; }
  [[nodiscard]] double mass_mg() const { return to_mg(mass_); }
  [[nodiscard]] double capacity_mg() const { return capacity_mg_; }
  [[nodiscard]] double consolidation() const { return consolidation_; }
  /// Effective onset tilt now, for the given drive (0..1).
  [[nodiscard]] double onset_deg(double drive_0_1) const;

  /// Adds up to the free capacity; returns what was accepted (the rest stays outside).
  MassQuanta add(MassQuanta q);
  /// Advances by dt_s >= 0 at the given tilt, angular acceleration and drive; returns the
  /// quanta that flowed out (already removed from the contents).
  MassQuanta step(double dt_s, double tilt_deg, double angular_accel_deg_per_s2, double drive_0_1,
                  std::mt19937_64& rng);

 private:
  MaterialPreset material_;
  double capacity_mg_;
  MassQuanta mass_ = 0;
  double consolidation_ = 0.0;
  bool pouring_ = false;
  double episode_factor_ = 1.0;
};

/// A log-normal factor with mean 1 and the given coefficient of variation.
double lognormal_factor(double cv, std::mt19937_64& rng);

}  // namespace granular::world
