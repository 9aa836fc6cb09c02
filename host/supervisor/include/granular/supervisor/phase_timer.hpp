#pragma once
// Accumulates clock time per dispensing phase (the paper's t_p, t_s, t_d, t_t).
#include <array>

#include "granular/common/clock.hpp"

namespace granular::supervisor {

enum class Phase { pile = 0, scoop = 1, adjust = 2, transfer = 3 };

class PhaseTimer {
 public:
  explicit PhaseTimer(const Clock& clock) : clock_(clock) {}
  /// Closes the running phase (if any) and starts `phase` now.
  void enter(Phase phase);
  /// Closes the running phase.
  void stop();
  /// Seconds accumulated in `phase` so far (including the running one).
  [[nodiscard]] double seconds(Phase phase) const;

 private:
  const Clock& clock_;
  std::array<Nanoseconds, 4> total_{};
  int running_ = -1;
  Nanoseconds since_{0};
};

}  // namespace granular::supervisor
