#pragma once
// The bench's runner on the in-process simulated cell: a fresh world (session) per request,
// the supervisor's dispense on it, models shared across the requests of one bench and
// trained first when the store has none for the cell and material.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "granular/eval/bench.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::eval {

struct SimulatedRunnerOptions {
  supervisor::CellConfig cell = supervisor::builtin_simulated_cell();
  std::string material;              ///< preset name or YAML file; empty: the cell's material
  std::filesystem::path store_path;  ///< the trial store the models come from and runs go to
  int train_trials = 100;            ///< training cycles when the models are not ready
  std::uint64_t train_seed = 1;      ///< seeds the training cycles' worlds and parameters
};

class SimulatedRunner final : public RequestRunner {
 public:
  /// Opens one session to learn the cell's configuration (the material name comes from the
  /// preset), then the store. Throws UsageError: the cell file is not a simulated cell,
  /// train_trials < 1, a bad material, the store cannot be opened; CellFault: no simulated
  /// cell backend. Nothing is written when it throws before the store is opened.
  SimulatedRunner(supervisor::CellBackends backends, SimulatedRunnerOptions options);

  /// Builds the models when a strategy needs them (gpr, oracle); if they are not ready,
  /// first collects `train_trials` training cycles, each on a fresh world with a random
  /// source mass of 1000-3500 mg and without pile strokes (see simulated_runner.cpp), then refits.
  /// `progress(done, total)` after each cycle. A cycle that ends in a CellFault keeps the trials it
  /// committed and is counted in failed_cycles(). Throws CellFault if more than half the cycles
  /// fail or the models are still not ready after training.
  void prepare(const std::vector<Strategy>& strategies,
               const std::function<void(int done, int total)>& progress = {});

  /// One dispense on a fresh world. prepare() must have run for gpr/oracle (else
  /// UsageError). Throws CellFault/UsageError as Supervisor::dispense does.
  DispenseResult run(const BenchRequest& request, Strategy strategy, std::uint64_t seed) override;

  /// The cell as in force (material filled in from the preset).
  [[nodiscard]] const supervisor::CellConfig& cell() const { return cell_; }
  [[nodiscard]] store::TrialStore& store() { return store_; }
  [[nodiscard]] const supervisor::CellBackends& backends() const { return backends_; }
  /// Training cycles run by prepare() (0 when the store already had models).
  [[nodiscard]] int trained_cycles() const { return trained_cycles_; }
  /// Training cycles that ended in a CellFault.
  [[nodiscard]] int failed_cycles() const { return failed_cycles_; }

 private:
  static std::unique_ptr<supervisor::CellSession> open(const supervisor::CellBackends& backends,
                                                       const SimulatedRunnerOptions& options,
                                                       double container_mg, std::uint64_t seed);
  static supervisor::CellConfig probe(const supervisor::CellBackends& backends,
                                      const SimulatedRunnerOptions& options);
  supervisor::CellBackends backends_;
  SimulatedRunnerOptions options_;
  supervisor::CellConfig cell_;  ///< before store_: bad options are refused before the file is made
  store::TrialStore store_;
  std::unique_ptr<supervisor::ModelSet> models_;
  int trained_cycles_ = 0;
  int failed_cycles_ = 0;
};

}  // namespace granular::eval
