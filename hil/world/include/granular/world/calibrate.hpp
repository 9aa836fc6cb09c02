#pragma once
// Calibration of a material preset against the paper's observations: simulated trials
// driven by scripted scoop poses (scripted_tool.hpp), summarised beside the paper's
// figures (docs/reference/world-model.md, "Calibration targets").
#include <cstdint>
#include <string>
#include <vector>

#include "granular/world/world.hpp"

namespace granular::world {

struct CalibrationRow {
  std::string observation;  ///< what was simulated
  std::string paper;        ///< the paper's figure, as text
  double paper_low_mg;      ///< the paper's range (for the order-of-magnitude check)
  double paper_high_mg;
  std::vector<double> trials_mg;  ///< the simulated outcomes
  [[nodiscard]] double mean_mg() const;
  [[nodiscard]] double sd_mg() const;
  [[nodiscard]] double min_mg() const;
  [[nodiscard]] double max_mg() const;
};

struct CalibrationOptions {
  WorldConfig cell = WorldConfig::defaults();
  int trials = 8;  ///< per observation (>= 1)
  std::uint64_t seed = 1;
};

/// Runs every calibration scenario `trials` times (seeds seed, seed+1, ...). Throws
/// std::invalid_argument if trials < 1.
std::vector<CalibrationRow> run_calibration(const CalibrationOptions& options);

/// The table: observation, paper, simulated mean +- sd [min, max].
std::string format_calibration(const std::vector<CalibrationRow>& rows);

// The individual scenarios (one trial each; exposed for tests). Masses in mg.
double trial_straight_scoop(const WorldConfig& cell, double container_mg, std::uint64_t seed);
double trial_scoop_after_piles(const WorldConfig& cell, double container_mg, int pile_strokes,
                               std::uint64_t seed);
/// Scoops from a deep layer to get a full-ish scoop, then pours into the target at
/// tilt_deg; returns {in-scoop before the pour, poured into the target}.
std::pair<double, double> trial_pour(const WorldConfig& cell, double tilt_deg,
                                     double accel_deg_per_s2, std::uint64_t seed);

}  // namespace granular::world
