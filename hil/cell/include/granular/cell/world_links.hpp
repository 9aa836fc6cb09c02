#pragma once
// The small links between the world and the simulated parts of the cell: the board's ADC
// reads the world's scale pan; the oracle's truth probe reads the world's contents. The
// probe is the only way host-side code reaches the world's truth, and only the simulated
// cell hands it out.
#include "granular/firmware/sim/adc_sample_source.hpp"
#include "granular/supervisor/ports.hpp"
#include "granular/world/world.hpp"

namespace granular::cell {

/// The simulated board's ADC wired to the world's scale pan.
class WorldScaleAdc final : public firmware::sim::AdcSampleSource {
 public:
  explicit WorldScaleAdc(world::World& world) : world_(world) {}
  std::int32_t sample_counts(std::uint64_t t_us) override {
    return world_.scale_adc_counts(std::chrono::microseconds(t_us));
  }

 private:
  world::World& world_;
};

/// The world's truth, for the oracle strategy and true_dispensed_mg (simulated cell only).
class WorldTruth final : public supervisor::TruthProbe {
 public:
  explicit WorldTruth(const world::World& world) : world_(world) {}
  [[nodiscard]] double in_source_mg() const override { return world_.mass_in_source_mg(); }
  [[nodiscard]] double in_scoop_mg() const override { return world_.mass_in_scoop_mg(); }
  [[nodiscard]] double in_target_mg() const override { return world_.mass_in_target_mg(); }
  [[nodiscard]] std::optional<double> in_target_at_mg(int position) const override {
    if (position < 0 || position > static_cast<int>(world_.config().rack.size()))
      return std::nullopt;
    return world_.mass_in_target_at_mg(position);
  }

 private:
  const world::World& world_;
};

}  // namespace granular::cell
