#include "granular/eval/simulated_runner.hpp"

#include <fmt/format.h>

#include <random>

#include "granular/common/errors.hpp"
#include "granular/eval/seed_streams.hpp"
#include "granular/supervisor/supervisor.hpp"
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
  supervisor::SceneAssessment assess_toward(
      double source_mass_mg, const std::optional<supervisor::PointMm>& pile_point) override {
    auto scene = inner_.assess_toward(source_mass_mg, pile_point);
    scene.strokes.clear();
    return scene;
  }
  std::optional<supervisor::SeenInputs> seen_along(const supervisor::ScoopPath& path) override {
    return inner_.seen_along(path);
  }

 private:
  supervisor::PerceptionPort& inner_;
};

}  // namespace

struct SimulatedRunner::Lane {
  Lane(const std::filesystem::path& path) : store(path) {}
  store::TrialStore store;
  std::unique_ptr<supervisor::ModelSet> models;  ///< null for the strategies without models
};

SimulatedRunner::SimulatedRunner(supervisor::CellBackends backends, SimulatedRunnerOptions options)
    : backends_(std::move(backends)),
      options_(std::move(options)),
      cell_(probe(backends_, options_)),
      store_(options_.store_path) {}

SimulatedRunner::~SimulatedRunner() = default;

supervisor::CellConfig SimulatedRunner::probe(const supervisor::CellBackends& backends,
                                              const SimulatedRunnerOptions& options) {
  if (!options.cell.simulated())
    throw UsageError("granular bench runs on the in-process simulated cell; cell '" +
                     options.cell.name + "' is of kind " + options.cell.kind);
  if (options.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  if (options.train_seed > kMaxStreamSeed)
    throw UsageError(
        fmt::format("--train-seed {}: must be at most {}", options.train_seed, kMaxStreamSeed));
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
  sim.mismatches = options.mismatches;
  return backends.open_simulated(options.cell, sim);
}

void SimulatedRunner::train(const std::function<void(int, int)>& progress) {
  if (!backends_.make_models) throw CellFault("this build has no models");
  auto models = backends_.make_models(store_, cell_);
  if (models->scoop().ready() && models->pour().ready()) return;
  // Training as `granular train` does it on the simulated cell: a fresh world per cycle, its
  // seed from the training stream (no bench suite draws from it).
  std::mt19937_64 rng(options_.train_seed * 7919 + 17);
  std::uniform_real_distribution<double> mass(1000.0, 3500.0);
  const int n = options_.train_trials;
  std::string last_fault;
  for (int i = 0; i < n; ++i) {
    auto session =
        open(backends_, options_, mass(rng),
             world_seed(SeedStream::training, options_.train_seed, static_cast<std::uint64_t>(i)));
    supervisor::CellPorts ports = session->ports();
    ports.truth = nullptr;  // training decides as on a real cell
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
  models->refit(store_, cell_.name, cell_.material.name);
  if (!models->scoop().ready() || !models->pour().ready())
    throw CellFault(fmt::format("the models of {} / {} are not ready after {} training cycles",
                                cell_.name, cell_.material.name, n));
}

void SimulatedRunner::prepare(const std::vector<Strategy>& strategies,
                              const std::function<void(int, int)>& progress) {
  train(progress);
  std::filesystem::path dir = options_.lanes_dir;
  if (dir.empty())
    dir = options_.store_path.parent_path() / (options_.store_path.stem().string() + "-lanes");
  for (Strategy s : strategies) {
    if (lanes_.count(s)) continue;
    const std::filesystem::path path =
        dir / fmt::format("store-{}.sqlite", supervisor::to_string(s));
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"})
      std::filesystem::remove(path.string() + suffix, ec);  // a lane of an earlier bench
    store_.copy_to(path);
    auto lane = std::make_unique<Lane>(path);
    if (supervisor::uses_models(s)) {
      lane->models = backends_.make_models(lane->store, cell_);
      if (!lane->models->scoop().ready() || !lane->models->pour().ready())
        throw CellFault(fmt::format("the models of {} / {} fitted from {} are not ready",
                                    cell_.name, cell_.material.name, path.string()));
    }
    lanes_.emplace(s, std::move(lane));
  }
}

SimulatedRunner::Lane& SimulatedRunner::lane(Strategy strategy) {
  const auto it = lanes_.find(strategy);
  if (it == lanes_.end())
    throw UsageError(fmt::format("SimulatedRunner: prepare() was not called for {}",
                                 supervisor::to_string(strategy)));
  return *it->second;
}

const store::TrialStore* SimulatedRunner::lane_store(Strategy strategy) const {
  const auto it = lanes_.find(strategy);
  return it == lanes_.end() ? nullptr : &it->second->store;
}

std::optional<StoreDigest> SimulatedRunner::digest(Strategy strategy) {
  const auto it = lanes_.find(strategy);
  if (it == lanes_.end()) return std::nullopt;
  const store::TrialStore& s = it->second->store;
  return StoreDigest{s.trials_sha256(), s.all_trials().size()};
}

DispenseResult SimulatedRunner::run(const BenchRequest& request, Strategy strategy,
                                    std::uint64_t seed) {
  Lane& l = lane(strategy);
  auto session = open(backends_, options_, request.container_mg, seed);
  supervisor::CellPorts ports = session->ports();
  if (l.models) {
    ports.scoop_model = &l.models->scoop();
    ports.pour_model = &l.models->pour();
  }
  return supervisor::dispense_refereed(
      *session, ports, session->config(), l.store,
      supervisor::DispenseRequest{request.target_mg, strategy, options_.tolerance_mg},
      options_.settings);
}

}  // namespace granular::eval
