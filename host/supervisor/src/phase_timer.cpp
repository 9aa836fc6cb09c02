#include "granular/supervisor/phase_timer.hpp"

#include <chrono>

namespace granular::supervisor {

void PhaseTimer::enter(Phase phase) {
  stop();
  running_ = static_cast<int>(phase);
  since_ = clock_.now();
}

void PhaseTimer::stop() {
  if (running_ >= 0) total_[static_cast<std::size_t>(running_)] += clock_.now() - since_;
  running_ = -1;
}

double PhaseTimer::seconds(Phase phase) const {
  Nanoseconds t = total_[static_cast<std::size_t>(phase)];
  if (running_ == static_cast<int>(phase)) t += clock_.now() - since_;
  return std::chrono::duration<double>(t).count();
}

}  // namespace granular::supervisor
