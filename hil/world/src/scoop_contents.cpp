#include "granular/world/scoop_contents.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granular::world {

double lognormal_factor(double cv, std::mt19937_64& rng) {
  if (cv <= 0.0) return 1.0;
  const double s2 = std::log1p(cv * cv);
  std::normal_distribution<double> n(-0.5 * s2, std::sqrt(s2));
  return std::exp(n(rng));
}

ScoopContents::ScoopContents(const MaterialPreset& material, double capacity_mg)
    : material_(material), capacity_mg_(capacity_mg) {
  if (!(capacity_mg > 0.0) || !std::isfinite(capacity_mg))
    throw std::invalid_argument("ScoopContents: capacity must be > 0 mg");
}

double ScoopContents::onset_deg(double drive) const {
  const double fill = std::clamp(mass_mg() / capacity_mg_, 0.0, 1.0);
  return material_.onset_empty_deg - (material_.onset_empty_deg - material_.onset_full_deg) * fill +
         material_.consolidation_onset_gain_deg * consolidation_ -
         material_.vibration_onset_drop_deg * std::clamp(drive, 0.0, 1.0);
}

MassQuanta ScoopContents::add(MassQuanta q) {
  if (q <= 0) return 0;
  const MassQuanta room = std::max<MassQuanta>(0, to_quanta(capacity_mg_) - mass_);
  const MassQuanta accepted = std::min(q, room);
  if (accepted > 0) {
    consolidation_ *= static_cast<double>(mass_) / static_cast<double>(mass_ + accepted);
    mass_ += accepted;
  }
  return accepted;
}

MassQuanta ScoopContents::step(double dt_s, double tilt_deg, double angular_accel_deg_per_s2,
                               double drive, std::mt19937_64& rng) {
  if (mass_ == 0 || dt_s <= 0.0) {
    pouring_ = false;
    return 0;
  }
  if (tilt_deg > 100.0) {  // upside down: everything falls out
    const MassQuanta all = mass_;
    mass_ = 0;
    pouring_ = false;
    return all;
  }
  // What the tilted scoop can hold at all: above it, material spills fast.
  const double hold_share =
      std::clamp((material_.retention_zero_tilt_deg - tilt_deg) /
                     (material_.retention_zero_tilt_deg - material_.retention_full_tilt_deg),
                 0.0, 1.0);
  const double over_mg = std::max(0.0, mass_mg() - hold_share * capacity_mg_);
  const double excess = tilt_deg - onset_deg(drive);
  if (excess <= 0.0 && over_mg <= 0.0) {
    pouring_ = false;
    if (drive > 0.05 && tilt_deg < 10.0)
      consolidation_ +=
          (1.0 - consolidation_) * (1.0 - std::exp(-dt_s * drive / material_.consolidation_time_s));
    return 0;
  }
  if (!pouring_) {
    pouring_ = true;
    episode_factor_ = lognormal_factor(material_.pour_noise_cv, rng);
  }
  const double m_mg = mass_mg();
  const double rate_mg_per_s =
      over_mg / material_.spill_time_s +
      material_.flow_rate_per_s * m_mg * std::pow(std::max(0.0, excess), material_.flow_exponent) *
          (1.0 + material_.flow_accel_gain_per_deg_per_s2 * std::abs(angular_accel_deg_per_s2)) *
          (1.0 + material_.vibration_rate_gain * std::clamp(drive, 0.0, 1.0)) * episode_factor_;
  // Expected outflow this step, never more than an exponential decay could take.
  const double expected_mg = m_mg * (1.0 - std::exp(-rate_mg_per_s * dt_s / m_mg));
  const double grains_mean = expected_mg / material_.grain_mass_mg;
  std::poisson_distribution<long long> grains(std::max(grains_mean, 1e-12));
  const long long count = grains(rng);
  MassQuanta out = std::min(mass_, to_quanta(static_cast<double>(count) * material_.grain_mass_mg));
  // Less than a grain left: it goes with the next grain.
  if (mass_ - out < to_quanta(material_.grain_mass_mg) && count > 0) out = mass_;
  mass_ -= out;
  return out;
}

}  // namespace granular::world
