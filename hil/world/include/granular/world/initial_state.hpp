#pragma once
// Seeded initial material distributions in the source container (what the perception
// pipeline sees before the first action).
#include <cstdint>
#include <string>

#include "granular/world/height_field.hpp"

namespace granular::world {

enum class InitialLayout {
  even_layer,    ///< the whole floor covered evenly (small ripples)
  patches,       ///< 2-5 round patches of varying size
  streaks,       ///< 2-4 elongated streaks (as left by earlier strokes)
  spread_piles,  ///< 1-3 partly spread piles over a thin background layer
  random,        ///< one of the above, chosen by the seed
};

/// Parses "even_layer", "patches", "streaks", "spread_piles", "random".
/// Throws std::invalid_argument for anything else.
InitialLayout parse_initial_layout(const std::string& name);
const char* to_string(InitialLayout layout);

/// Fills an empty field with exactly `total_mass_mg` (to one mass quantum) in the given
/// layout, then relaxes it to the angle of repose. Deterministic for a seed.
/// Throws std::invalid_argument if the field is not empty or the mass is negative/NaN.
/// Returns the layout actually used (resolves `random`).
InitialLayout generate_initial_state(HeightField& field, InitialLayout layout, double total_mass_mg,
                                     std::uint64_t seed);

}  // namespace granular::world
