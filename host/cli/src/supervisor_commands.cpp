#include "granular/cli/supervisor_commands.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "granular/common/errors.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/supervisor/trainer.hpp"

namespace granular::cli {

using namespace granular::supervisor;  // the method's types, used throughout

namespace {

constexpr int kDefaultTrainingTrials = 100;

struct CommonOptions {
  std::string cell_file;
  std::string store_file;
  std::optional<double> container_mg;
  std::string material;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> mismatches;
};

struct DispenseOptions {
  double target_mg = 0;
  std::string strategy = "gpr";
  bool json = false;
  int train_trials = kDefaultTrainingTrials;
};

/// `mismatch_names`: the simulated cell's world mismatches, for the help text.
void add_cell_options(CLI::App* cmd, CommonOptions& o, bool simulated_options,
                      const std::string& mismatch_names) {
  cmd->add_option("--cell", o.cell_file, "Cell file (YAML); default: the built-in simulated cell");
  cmd->add_option(
      "--store", o.store_file,
      "Trial store (SQLite); default: $GRANULAR_STORE or ~/.local/share/granular/store.sqlite");
  if (simulated_options) {
    cmd->add_option(
        "--container", o.container_mg,
        "Simulated cell: material in the source container at the start, mg (default 2000)");
    cmd->add_option("--material", o.material,
                    "Simulated cell: material preset name or preset YAML file");
    cmd->add_option("--seed", o.seed, "Simulated cell: the world's seed (default 1)");
    cmd->add_option("--mismatch", o.mismatches,
                    "Simulated cell: world mismatches NAME[,NAME] (all: every one): the world "
                    "departs from the cell file, the host keeps its assumptions (also in the "
                    "worlds a first-use training runs on): " +
                        mismatch_names)
        ->delimiter(',');
  }
}

CellConfig load_config(const CommonOptions& o) {
  return o.cell_file.empty() ? builtin_simulated_cell() : load_cell_file(o.cell_file);
}

std::unique_ptr<CellSession> open_session(const CellBackends& backends, const CellConfig& config,
                                          const CommonOptions& o) {
  if (config.simulated()) {
    SimulatedCellOptions sim;
    if (o.container_mg) {
      if (!(*o.container_mg > 0) || *o.container_mg > 100000)
        throw UsageError(
            fmt::format("--container {} mg: must be > 0 and at most 100000", *o.container_mg));
      sim.container_mg = *o.container_mg;
    }
    sim.material = o.material;
    if (o.seed) sim.seed = *o.seed;
    sim.mismatches = o.mismatches;
    if (!backends.open_simulated) throw CellFault("this build has no simulated cell");
    return backends.open_simulated(config, sim);
  }
  if (o.container_mg || !o.material.empty() || o.seed || !o.mismatches.empty())
    throw UsageError(
        "--container, --material, --seed and --mismatch apply to the simulated cell only (cell "
        "file " +
        o.cell_file + " is a hardware cell)");
  if (!backends.open_hardware) throw CellFault("this build has no drivers for a hardware cell");
  return backends.open_hardware(config);
}

store::TrialStore open_store(const CommonOptions& o) {
  return store::TrialStore(o.store_file.empty() ? store::default_store_path()
                                                : std::filesystem::path(o.store_file));
}

bool interactive() {
  return ::isatty(STDERR_FILENO) != 0;
}

/// Runs `n` training cycles. On the simulated cell each cycle gets a fresh world with a
/// random source mass (1000-3500 mg) and seed, so the trials span the edge and regular
/// cases; a hardware cell trains on what its source holds.
void train(const CellBackends& backends, const CellConfig& config, const CommonOptions& o,
           store::TrialStore& store, int n, bool show) {
  std::mt19937_64 rng(o.seed.value_or(1) * 7919 + 17);
  std::unique_ptr<CellSession> session;
  int added = 0;
  for (int i = 0; i < n; ++i) {
    if (config.simulated()) {
      CommonOptions cycle = o;
      std::uniform_real_distribution<double> mass(1000.0, 3500.0);
      cycle.container_mg = o.container_mg ? *o.container_mg : mass(rng);
      cycle.seed = o.seed.value_or(1) * 100003 + static_cast<std::uint64_t>(i);
      session = open_session(backends, config, cycle);
    } else if (!session) {
      session = open_session(backends, config, o);
    }
    Trainer trainer(session->clock(), session->config(), session->ports(), store);
    added += trainer.run_cycle(rng);
    if (show) std::fprintf(stderr, "\rtraining: %d/%d cycles, %d trials", i + 1, n, added);
  }
  if (show) std::fputc('\n', stderr);
}

void print_summary(const DispenseResult& r) {
  std::printf("%s case, strategy %s: dispensed %.2f mg for %.1f mg (error %+.2f mg, %s)\n",
              to_string(r.dispense_case), to_string(r.strategy), r.dispensed_mg, r.target_mg,
              r.error_mg, r.within_tolerance ? "within tolerance" : "OUTSIDE tolerance");
  if (r.true_dispensed_mg)
    std::printf("  simulated world: %.3f mg arrived in the target container\n",
                *r.true_dispensed_mg);
  std::printf(
      "  t_o %.1f s = pile building t_p %.1f s + scooping t_s %.1f s + adjusting t_d %.1f s;"
      " transfer t_t %.1f s\n",
      r.t_o_s, r.t_p_s, r.t_s_s, r.t_d_s, r.t_t_s);
  std::printf(
      "  %d scoop(s), %d pile stroke(s), %d bulk pour(s), %d shake(s)%s%s\n", r.scoops,
      r.pile_strokes, r.bulk_pours, r.shakes,
      r.undershoots ? fmt::format(", {} undershoot(s) recovered", r.undershoots).c_str() : "",
      r.portions ? fmt::format(", delivered in {} portions", r.portions + 1).c_str() : "");
  if (!r.message.empty()) std::printf("  %s\n", r.message.c_str());
}

void run_dispense(const CellBackends& backends, const CommonOptions& o, const DispenseOptions& d) {
  const Strategy strategy = strategy_from_string(d.strategy);
  const CellConfig config = load_config(o);
  if (reads_truth(strategy) && !config.simulated())
    throw UsageError("the oracle strategy needs the simulated cell (it reads the world's truth)");
  if (!(d.target_mg >= config.limits.min_target_mg && d.target_mg <= config.limits.max_target_mg))
    throw UsageError(fmt::format("target {} mg is outside {}-{} mg", d.target_mg,
                                 config.limits.min_target_mg, config.limits.max_target_mg));
  if (d.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  store::TrialStore store = open_store(o);
  std::unique_ptr<CellSession> session = open_session(backends, config, o);
  const CellConfig cell = session->config();  // a copy: session is replaced after training
  const bool show = interactive() && !d.json;

  std::unique_ptr<ModelSet> models;
  CellPorts ports = session->ports();
  if (uses_models(strategy)) {
    if (!backends.make_models) throw CellFault("this build has no models");
    models = backends.make_models(store, cell);
    if (!models->scoop().ready() || !models->pour().ready()) {
      // A fresh install trains itself on first use.
      std::fprintf(stderr,
                   "granular: no trained models for %s / %s: collecting %d training "
                   "trials first\n",
                   cell.name.c_str(), cell.material.name.c_str(), d.train_trials);
      // The cell is closed while training opens its own, and opened again after: a hardware
      // cell's transports (its EGM port, its CAN socket) serve one session at a time.
      ports = CellPorts{};
      session.reset();
      train(backends, config, o, store, d.train_trials, show);
      models->refit(store, cell.name, cell.material.name);
      session = open_session(backends, config, o);  // a fresh cell for the dispense itself
      ports = session->ports();
    }
    ports.scoop_model = &models->scoop();
    ports.pour_model = &models->pour();
  }
  ProgressSink progress;
  if (show)
    progress = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
  const DispenseResult r = dispense_refereed(*session, ports, cell, store,
                                             DispenseRequest{d.target_mg, strategy}, {}, progress);
  if (d.json)
    std::printf("%s\n", to_json(r).c_str());
  else
    print_summary(r);
  std::fflush(stdout);
  if (!r.within_tolerance) throw CellFault("the dispense missed its tolerance: " + r.message);
}

void run_status(const CellBackends& backends, const CommonOptions& o) {
  const CellConfig config = load_config(o);
  std::unique_ptr<CellSession> session = open_session(backends, config, o);
  std::printf("cell: %s (%s)\n", session->config().name.c_str(), session->config().kind.c_str());
  for (const auto& [key, value] : session->status())
    std::printf("%s: %s\n", key.c_str(), value.c_str());
}

void run_train(const CellBackends& backends, const CommonOptions& o, int trials, bool refit_only) {
  if (trials < 0 || trials > 100000) throw UsageError("--trials must be in 0..100000");
  const CellConfig config = load_config(o);
  store::TrialStore store = open_store(o);
  if (!refit_only && trials > 0) train(backends, config, o, store, trials, interactive());
  if (!backends.make_models) throw CellFault("this build has no models");
  CellConfig cell = config;
  if (config.simulated() && !o.material.empty()) {
    // The material name comes from the simulated cell's preset.
    cell = open_session(backends, config, o)->config();
  }
  auto models = backends.make_models(store, cell);
  models->refit(store, cell.name, cell.material.name);
  std::printf(
      "%zu scoop, %zu pour, %zu stroke, %zu shake trials for %s / %s; models %s\n",
      store.trial_count(store::TrialKind::scoop, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::pour, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::stroke, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::shake, cell.name, cell.material.name), cell.name.c_str(),
      cell.material.name.c_str(),
      models->scoop().ready() && models->pour().ready() ? "ready" : "NOT ready (too few trials)");
}

void run_export(const CommonOptions& o, bool csv, const std::string& table,
                const std::string& out_file) {
  if (!csv) throw UsageError("store export: only --csv is supported; pass --csv");
  if (table != "trials" && table != "dispenses")
    throw UsageError("store export: --table must be trials or dispenses, not " + table);
  const std::filesystem::path path =
      o.store_file.empty() ? store::default_store_path() : std::filesystem::path(o.store_file);
  if (!std::filesystem::exists(path))
    throw UsageError("store " + path.string() + " does not exist");
  store::TrialStore store(path);
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!out_file.empty()) {
    file.open(out_file);
    if (!file) throw UsageError("cannot write " + out_file);
    out = &file;
  }
  if (table == "trials")
    store.export_trials_csv(*out);
  else
    store.export_dispenses_csv(*out);
}

}  // namespace

void add_supervisor_commands(CLI::App& app, CellBackends backends) {
  auto shared_backends = std::make_shared<CellBackends>(std::move(backends));
  std::string mismatch_names;
  for (const MismatchInfo& m : shared_backends->mismatches)
    mismatch_names += (mismatch_names.empty() ? "" : ", ") + m.name;
  if (mismatch_names.empty()) mismatch_names = "none in this build";

  {
    auto o = std::make_shared<CommonOptions>();
    auto d = std::make_shared<DispenseOptions>();
    CLI::App* cmd = app.add_subcommand(
        "dispense", "Dispense a target mass into the target container (the main job)");
    cmd->add_option("--target", d->target_mg, "Target mass, mg (20-200 by default)")->required();
    cmd->add_option("--strategy", d->strategy,
                    "gpr (default), baseline, baseline-saturate, gpr-no-pour, or oracle (simulated "
                    "cell only); see docs/evaluation.md");
    cmd->add_flag("--json", d->json, "Print one JSON object with the result");
    cmd->add_option("--train-trials", d->train_trials,
                    "Training trials collected on first use when no models exist (default 100)");
    add_cell_options(cmd, *o, true, mismatch_names);
    cmd->callback([shared_backends, o, d] { run_dispense(*shared_backends, *o, *d); });
  }
  {
    auto o = std::make_shared<CommonOptions>();
    CLI::App* cmd = app.add_subcommand(
        "status", "Cell connection, firmware and protocol version, scale reading, robot state");
    add_cell_options(cmd, *o, true, mismatch_names);
    cmd->callback([shared_backends, o] { run_status(*shared_backends, *o); });
  }
  {
    auto o = std::make_shared<CommonOptions>();
    auto trials = std::make_shared<int>(kDefaultTrainingTrials);
    auto refit = std::make_shared<bool>(false);
    CLI::App* cmd = app.add_subcommand(
        "train", "Collect randomised training trials on the cell and refit the models");
    cmd->add_option("--trials", *trials, "Training cycles (each a scoop and a pour; default 100)");
    cmd->add_flag("--refit-only", *refit, "Only refit the models to the store's trials");
    add_cell_options(cmd, *o, true, mismatch_names);
    cmd->callback(
        [shared_backends, o, trials, refit] { run_train(*shared_backends, *o, *trials, *refit); });
  }
  {
    CLI::App* store_cmd = app.add_subcommand("store", "The trial store");
    store_cmd->require_subcommand(1);
    auto o = std::make_shared<CommonOptions>();
    auto csv = std::make_shared<bool>(false);
    auto table = std::make_shared<std::string>("trials");
    auto out = std::make_shared<std::string>();
    CLI::App* exp = store_cmd->add_subcommand("export", "Export the store's trials or dispenses");
    exp->add_flag("--csv", *csv, "As CSV");
    exp->add_option("--table", *table, "trials (default) or dispenses");
    exp->add_option("--out", *out, "Write to this file instead of stdout");
    exp->add_option("--store", o->store_file, "Trial store (SQLite)");
    exp->callback([o, csv, table, out] { run_export(*o, *csv, *table, *out); });
  }
}

}  // namespace granular::cli
