#include "granular/eval/simulated_runner.hpp"

#include <fmt/format.h>

#include <random>

#include "granular/common/errors.hpp"
#include "granular/supervisor/trainer.hpp"

namespace granular::eval {

namespace {

/// Training without pile strokes: the scene's candidate strokes are withheld, so the
/// Trainer goes straight to the scoop. (The Trainer does not skip a stroke the robot
/// refuses to plan, and on the simulated cell's default geometry most candidates are
/// refused, which ended whole cycles; the scoop, pour and shake trials the models need are
/// unaffected. The dispenses themselves still build piles.)
class NoStrokePerception final : public supervisor::PerceptionPort {
 public:
  explicit NoStrokePerception(supervisor::PerceptionPort& inner) : inner_(inner) {}
  supervisor::SceneAssessment assess(double source_mass_mg) override {
    auto scene = inner_.assess(source_mass_mg);
    scene.strokes.clear();
    return scene;
  }

 private:
  supervisor::PerceptionPort& inner_;
};

}  // namespace

SimulatedRunner::SimulatedRunner(supervisor::CellBackends backends, SimulatedRunnerOptions options)
    : backends_(std::move(backends)),
      options_(std::move(options)),
      cell_(probe(backends_, options_)),
      store_(options_.store_path) {}

supervisor::CellConfig SimulatedRunner::probe(const supervisor::CellBackends& backends,
                                              const SimulatedRunnerOptions& options) {
  if (!options.cell.simulated())
    throw UsageError("granular bench runs on the in-process simulated cell; cell '" +
                     options.cell.name + "' is of kind " + options.cell.kind);
  if (options.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  if (!backends.open_simulated) throw CellFault("this build has no simulated cell");
  return open(backends, options, 2000.0, 1)->config();
}

std::unique_ptr<supervisor::CellSession> SimulatedRunner::open(
    const supervisor::CellBackends& backends, const SimulatedRunnerOptions& options,
    double container_mg, std::uint64_t seed) {
  if (!(container_mg > 0) || container_mg > 100000)
    throw UsageError(fmt::format("container {} mg: must be > 0 and at most 100000", container_mg));
  supervisor::SimulatedCellOptions sim;
  sim.container_mg = container_mg;
  sim.material = options.material;
  sim.seed = seed;
  return backends.open_simulated(options.cell, sim);
}

void SimulatedRunner::prepare(const std::vector<Strategy>& strategies,
                              const std::function<void(int, int)>& progress) {
  bool needs_models = false;
  for (Strategy s : strategies) needs_models = needs_models || s != Strategy::baseline;
  if (!needs_models) return;
  if (!backends_.make_models) throw CellFault("this build has no models");
  models_ = backends_.make_models(store_, cell_);
  if (models_->scoop().ready() && models_->pour().ready()) return;
  // Training as `granular train` does it on the simulated cell: a fresh world per cycle.
  std::mt19937_64 rng(options_.train_seed * 7919 + 17);
  std::uniform_real_distribution<double> mass(1000.0, 3500.0);
  const int n = options_.train_trials;
  std::string last_fault;
  for (int i = 0; i < n; ++i) {
    auto session = open(backends_, options_, mass(rng),
                        options_.train_seed * 100003 + static_cast<std::uint64_t>(i));
    supervisor::CellPorts ports = session->ports();
    NoStrokePerception perception(*ports.perception);
    ports.perception = &perception;
    supervisor::Trainer trainer(session->clock(), session->config(), ports, store_);
    try {
      trainer.run_cycle(rng);
    } catch (const CellFault& e) {
      // The trials of the cycle up to the fault are committed and stay useful; the next
      // cycle gets a fresh world.
      ++failed_cycles_;
      last_fault = e.what();
      if (failed_cycles_ > n / 2)
        throw CellFault(fmt::format("training: {} of {} cycles failed, the last: {}",
                                    failed_cycles_, i + 1, last_fault));
    }
    ++trained_cycles_;
    if (progress) progress(i + 1, n);
  }
  models_->refit(store_, cell_.name, cell_.material.name);
  if (!models_->scoop().ready() || !models_->pour().ready())
    throw CellFault(fmt::format("the models of {} / {} are not ready after {} training cycles",
                                cell_.name, cell_.material.name, n));
}

DispenseResult SimulatedRunner::run(const BenchRequest& request, Strategy strategy,
                                    std::uint64_t seed) {
  auto session = open(backends_, options_, request.container_mg, seed);
  supervisor::CellPorts ports = session->ports();
  if (strategy != Strategy::baseline) {
    if (!models_)
      throw UsageError("SimulatedRunner: prepare() was not called for the model strategies");
    ports.scoop_model = &models_->scoop();
    ports.pour_model = &models_->pour();
  }
  supervisor::Supervisor supervisor(session->clock(), session->config(), ports, store_);
  return supervisor.dispense(supervisor::DispenseRequest{request.target_mg, strategy});
}

}  // namespace granular::eval
