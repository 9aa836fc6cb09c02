#pragma once
// The radical-inverse (van der Corput / Halton) low-discrepancy sequence: where the GP fit
// spreads its optimiser starts and the inverse solver its scan points.

#include <cstddef>

namespace granular::gpr {

/// Element `index` of the van der Corput sequence in `base` (the Halton sequence is one
/// base per dimension): the digits of `index` in `base` mirrored about the radix point,
/// in [0, 1). Index 0 is 0, so callers start at 1: halton(1, 2) = 0.5, halton(2, 2) = 0.25,
/// halton(3, 2) = 0.75, halton(1, 3) = 1/3, halton(2, 3) = 2/3. `base` must be >= 2 (not
/// checked; base 0 divides by zero, base 1 never ends).
[[nodiscard]] double halton(std::size_t index, std::size_t base);

}  // namespace granular::gpr
