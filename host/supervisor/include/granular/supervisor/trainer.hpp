#pragma once
// `granular train`: collects randomised trials on the current cell for the models' initial
// fit (the paper uses 100 trials).
#include <random>

#include "granular/common/clock.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/ports.hpp"
#include "granular/supervisor/settings.hpp"

namespace granular::supervisor {

class Trainer {
 public:
  /// Needs the scale, robot and perception ports. Throws std::invalid_argument otherwise.
  Trainer(Clock& clock, CellConfig cell, CellPorts ports, store::TrialStore& store,
          SupervisorSettings settings = {});
  /// One randomised cycle, every action committed as a training trial: assess; 0 to
  /// max_pile_strokes/2 pile strokes; a scoop; consolidation; a bulk pour with angle and
  /// acceleration drawn from the settings' bounds (if the scoop holds anything); two shakes
  /// at random tilts; then the scoop is emptied into the source. Returns the trials added.
  /// Throws CellFault on a cell fault.
  int run_cycle(std::mt19937_64& rng);

 private:
  /// Commits a training trial that began at `started_s` and ends now.
  void record(double started_s, const store::TrialData& data);
  Clock& clock_;
  CellConfig cell_;
  CellPorts ports_;
  store::TrialStore& store_;
  SupervisorSettings settings_;
  int added_ = 0;
};

}  // namespace granular::supervisor
