#pragma once
// The bench's runner on the in-process simulated cell: a fresh world (session) per request,
// the supervisor's dispense on it. The store is trained first when it has no models for the
// cell and material; then every strategy gets a copy of it of its own (its "lane": the
// store copy, the models fitted from it), so that nothing one strategy learns during the
// bench (online model updates, the timing model, the fine tuner's start tilt) reaches
// another.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "granular/eval/bench.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"
#include "granular/supervisor/settings.hpp"

namespace granular::eval {

struct SimulatedRunnerOptions {
  supervisor::CellConfig cell = supervisor::builtin_simulated_cell();
  std::string material;              ///< preset name or YAML file; empty: the cell's material
  std::filesystem::path store_path;  ///< the trial store trained in (and copied per strategy)
  /// Where each strategy's copy of the store goes (store-<strategy>.sqlite); empty: beside
  /// store_path, in <store stem>-lanes/. Copies of an earlier bench there are replaced.
  std::filesystem::path lanes_dir;
  int train_trials = 100;                   ///< training cycles when the models are not ready
  std::uint64_t train_seed = 1;             ///< seeds the training cycles' worlds (training stream)
  supervisor::SupervisorSettings settings;  ///< every strategy's supervisor settings
  /// Every request's tolerance (`granular bench --tolerance-mg`); empty: the cell's.
  std::optional<double> tolerance_mg;
  /// World mismatches (names of CellBackends::mismatches): world settings only.
  std::vector<std::string> mismatches;
};

class SimulatedRunner final : public RequestRunner {
 public:
  /// Opens one session to learn the cell's configuration (the material name comes from the
  /// preset), then the store. Throws UsageError: the cell file is not a simulated cell,
  /// train_trials < 1, a bad material or mismatch, the store cannot be opened; CellFault: no
  /// simulated cell backend. Nothing is written when it throws before the store is opened.
  SimulatedRunner(supervisor::CellBackends backends, SimulatedRunnerOptions options);
  ~SimulatedRunner() override;

  /// Trains the store if its models are not ready (whatever the strategies: the baselines'
  /// timing and start tilt come from the store too): `train_trials` training cycles, each on
  /// a fresh world of the training seed stream with a random source mass of 1000-3500 mg and
  /// without pile strokes (see simulated_runner.cpp), then a refit. Then gives each strategy
  /// its lane: a copy of the store and, for the strategies that use them, models fitted from
  /// that copy. `progress(done, total)` after each training cycle. A cycle that ends in a
  /// CellFault keeps the trials it committed and is counted in failed_cycles(). Throws
  /// CellFault if more than half the cycles fail or the models are still not ready.
  void prepare(const std::vector<Strategy>& strategies,
               const std::function<void(int done, int total)>& progress = {});

  /// One dispense on a fresh world, in the strategy's lane. The supervisor gets the truth
  /// probe only for the oracle; the result's true_dispensed_mg is the world's (the session's
  /// referee). prepare() must have run for this strategy (else UsageError). Throws
  /// CellFault/UsageError as Supervisor::dispense does. Lanes of different strategies may
  /// run on different threads at once; one lane runs one request at a time.
  DispenseResult run(const BenchRequest& request, Strategy strategy, std::uint64_t seed) override;

  /// The content digest of the strategy's lane store now (empty before prepare()).
  std::optional<StoreDigest> digest(Strategy strategy) override;

  /// The cell as in force (material filled in from the preset).
  [[nodiscard]] const supervisor::CellConfig& cell() const { return cell_; }
  /// The strategy's own store (its copy of the trained store and its runs' trials), or null
  /// before prepare() for it.
  [[nodiscard]] const store::TrialStore* lane_store(Strategy strategy) const;
  /// The trained store every lane started as a copy of.
  [[nodiscard]] store::TrialStore& store() { return store_; }
  [[nodiscard]] const supervisor::CellBackends& backends() const { return backends_; }
  /// Training cycles run by prepare() (0 when the store already had models).
  [[nodiscard]] int trained_cycles() const { return trained_cycles_; }
  /// Training cycles that ended in a CellFault.
  [[nodiscard]] int failed_cycles() const { return failed_cycles_; }

 private:
  struct Lane;
  static std::unique_ptr<supervisor::CellSession> open(const supervisor::CellBackends& backends,
                                                       const SimulatedRunnerOptions& options,
                                                       double container_mg, std::uint64_t seed);
  static supervisor::CellConfig probe(const supervisor::CellBackends& backends,
                                      const SimulatedRunnerOptions& options);
  void train(const std::function<void(int, int)>& progress);
  Lane& lane(Strategy strategy);
  supervisor::CellBackends backends_;
  SimulatedRunnerOptions options_;
  supervisor::CellConfig cell_;  ///< before store_: bad options are refused before the file is made
  store::TrialStore store_;
  std::map<Strategy, std::unique_ptr<Lane>> lanes_;
  int trained_cycles_ = 0;
  int failed_cycles_ = 0;
};

}  // namespace granular::eval
