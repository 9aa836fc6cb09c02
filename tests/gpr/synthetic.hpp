#pragma once
// Seeded synthetic trials for the GPR tests.
#include <cmath>
#include <random>
#include <vector>

#include "granular/gpr/training_data.hpp"

namespace granular::gpr::testing {

/// Scoop-like: score in [1, 6], container in {1000, 2000, 3000} mg; `unique` inputs, each
/// repeated `repeats` times; noise SD grows with the container mass when heteroscedastic.
inline std::vector<Trial> scoop_trials(int unique, int repeats, unsigned seed,
                                       bool heteroscedastic) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> score(1.0, 6.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Trial> out;
  for (int i = 0; i < unique; ++i) {
    const double s = score(rng);
    const double c = 1000.0 * (1 + i % 3);
    const double f = 130.0 / (1.0 + std::exp(-2.0 * (s - 4.0))) * c / 3000.0;
    const double sd = heteroscedastic ? 0.5 + 4.0 * (c - 1000.0) / 2000.0 : 2.0;
    for (int r = 0; r < repeats; ++r) out.push_back({{s, c}, f + sd * noise(rng)});
  }
  return out;
}

}  // namespace granular::gpr::testing
