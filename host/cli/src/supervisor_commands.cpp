#include "granular/cli/supervisor_commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "granular/cli/control_socket.hpp"
#include "granular/cli/run_log.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"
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
  // Safe operation and what a person follows (every command that operates the cell).
  std::optional<double> speed_scale;
  bool yes = false;
  std::string log_level = "info";
  std::string progress = "auto";
};

struct DispenseOptions {
  double target_mg = 0;
  std::optional<double> tolerance_mg;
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
  CellConfig c = o.cell_file.empty() ? builtin_simulated_cell() : load_cell_file(o.cell_file);
  if (o.speed_scale) {
    if (!(*o.speed_scale >= 0.1 && *o.speed_scale <= 1.0))
      throw UsageError(fmt::format("--speed-scale {}: must be in 0.1..1", *o.speed_scale));
    c.robot.speed_scale = *o.speed_scale;
  }
  return c;
}

/// The options of the commands that move the arm: speed, confirmation, log and progress.
void add_operation_options(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("--speed-scale", o.speed_scale,
                  "Replay every motion at this fraction of its speed, 0.1..1 (default: the cell "
                  "file's robot.speed_scale, else 1; first runs of a new cell: 0.25)");
  cmd->add_flag("--yes", o.yes,
                "Hardware cell: start training cycles and crash-recovery motions without asking "
                "(needed when stdin is not a terminal)");
  cmd->add_option("--log-level", o.log_level,
                  "Level of the run's log file in the state directory: trace, debug, info "
                  "(default), warn, error, off");
  cmd->add_option("--progress", o.progress,
                  "Progress on stderr: auto (default: plain lines; none with --json), plain (one "
                  "line per step with the elapsed time), none");
}

/// Asks a person before arm motions that start on their own on a hardware cell (training
/// cycles, crash recovery). Without a terminal the run needs --yes, else UsageError.
void confirm(const CommonOptions& o, const CellConfig& config, const std::string& what,
             RunLog* log) {
  if (config.simulated()) return;
  if (o.yes) {
    if (log) log->info("confirmed by --yes: " + what);
    return;
  }
  if (::isatty(STDIN_FILENO) == 0)
    throw UsageError(fmt::format("{} on hardware cell {}: confirm on a terminal, or pass --yes",
                                 what, config.name));
  std::fprintf(stderr, "granular: %s on hardware cell %s. Is the cell clear? Continue? [y/N] ",
               what.c_str(), config.name.c_str());
  std::fflush(stderr);
  std::string answer;
  if (!std::getline(std::cin, answer) || (answer != "y" && answer != "Y" && answer != "yes"))
    throw UsageError("not confirmed: " + what);
  if (log) log->info("confirmed on the terminal: " + what);
}

/// A run that operates the cell: stop on SIGINT/SIGTERM, the run's log file, and on a
/// hardware cell the control socket (`granular stop`) that says this process owns it.
struct Operation {
  Operation(const std::string& command, const CommonOptions& o, const CellConfig& config, bool json)
      : mode(progress_mode_from_string(o.progress)),
        log(command, o.log_level,
            json && mode == ProgressMode::automatic ? ProgressMode::none : mode) {
    clear_stop();
    install_stop_signals();
    log.info(fmt::format("cell {} ({}), speed scale {}", config.name, config.kind,
                         config.robot.speed_scale));
    if (!config.simulated()) control.emplace(control_socket_path(config.name), command);
  }
  ProgressMode mode;
  RunLog log;
  std::optional<ControlSocket> control;
};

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

/// Runs `n` training cycles. On the simulated cell each cycle gets a fresh world with a
/// random source mass (1000-3500 mg) and seed, so the trials span the edge and regular
/// cases; a hardware cell trains on what its source holds.
/// `n` training cycles; then, when `enough` is given, further cycles while it says no, up to
/// `most` cycles in all (a first use must end with models that have their trials: a cycle
/// whose scoop comes up empty makes no pour trial).
void train(const CellBackends& backends, const CellConfig& config, const CommonOptions& o,
           store::TrialStore& store, int n, RunLog& log,
           const std::function<bool()>& enough = nullptr, int most = 0) {
  std::mt19937_64 rng(o.seed.value_or(1) * 7919 + 17);
  std::unique_ptr<CellSession> session;
  std::optional<StopGuard> guard;  // on the session's clock; gone before the session
  int added = 0;
  for (int i = 0; i < n || (enough && i < most && !enough()); ++i) {
    if (i == n)
      log.progress(
          fmt::format("training: the models still lack trials after {} cycles: up to "
                      "{} more",
                      n, most - n));
    throw_if_stop_requested();
    if (config.simulated()) {
      CommonOptions cycle = o;
      std::uniform_real_distribution<double> mass(1000.0, 3500.0);
      cycle.container_mg = o.container_mg ? *o.container_mg : mass(rng);
      cycle.seed = o.seed.value_or(1) * 100003 + static_cast<std::uint64_t>(i);
      guard.reset();
      session = open_session(backends, config, cycle);
      guard.emplace(session->clock());
    } else if (!session) {
      session = open_session(backends, config, o);
      guard.emplace(session->clock());
    }
    Trainer trainer(session->clock(), session->config(), session->ports(), store);
    try {
      added += trainer.run_cycle(rng);
    } catch (const Aborted&) {
      // Stopped on request: the motor off by a board command; the arm holds where it is.
      try {
        session->ports().scale->stop_vibration();
      } catch (const std::exception& e) {
        log.warn(std::string("after the stop, the vibration motor did not confirm: ") + e.what());
      }
      log.progress(
          fmt::format("training stopped after {} of {} cycles ({} trials kept)", i, n, added));
      guard.reset();
      throw;
    }
    log.progress(
        fmt::format("training: {}/{} cycles, {} trials", i + 1, std::max(n, i + 1), added));
  }
  guard.reset();
}

void print_summary(const DispenseResult& r) {
  std::printf(
      "%s case, strategy %s: dispensed %.2f mg for %.1f mg (error %+.2f mg, %s +/- %g mg)\n",
      to_string(r.dispense_case), to_string(r.strategy), r.dispensed_mg, r.target_mg, r.error_mg,
      r.within_tolerance ? "within tolerance" : "OUTSIDE tolerance", r.tolerance_mg);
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
  const double tolerance_mg = resolve_tolerance_mg(d.tolerance_mg, config, "--tolerance-mg");
  if (d.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  Operation op("dispense", o, config, d.json);
  store::TrialStore store = open_store(o);
  if (needs_recovery(store, config.name))
    confirm(o, config,
            "the last dispense did not finish: the arm will empty the scoop into the source and "
            "go home (crash-recovery motions)",
            &op.log);
  std::unique_ptr<CellSession> session = open_session(backends, config, o);
  const CellConfig cell = session->config();  // a copy: session is replaced after training

  std::unique_ptr<ModelSet> models;
  CellPorts ports = session->ports();
  if (uses_models(strategy)) {
    if (!backends.make_models) throw CellFault("this build has no models");
    models = backends.make_models(store, cell);
    if (!models->scoop().ready() || !models->pour().ready()) {
      // A fresh install trains itself on first use.
      confirm(o, config,
              fmt::format("no trained models: {} training cycles will move the arm (up to {} "
                          "while a model still lacks its trials)",
                          d.train_trials, 2 * d.train_trials),
              &op.log);
      std::fprintf(stderr,
                   "granular: no trained models for %s / %s: collecting %d training "
                   "trials first\n",
                   cell.name.c_str(), cell.material.name.c_str(), d.train_trials);
      // The cell is closed while training opens its own, and opened again after: a hardware
      // cell's transports (its EGM port, its CAN socket) serve one session at a time.
      ports = CellPorts{};
      session.reset();
      const auto ready = [&] {
        models->refit(store, cell.name, cell.material.name);
        return models->scoop().ready() && models->pour().ready();
      };
      train(backends, config, o, store, d.train_trials, op.log, ready, 2 * d.train_trials);
      models->refit(store, cell.name, cell.material.name);
      session = open_session(backends, config, o);  // a fresh cell for the dispense itself
      ports = session->ports();
    }
    ports.scoop_model = &models->scoop();
    ports.pour_model = &models->pour();
  }
  ProgressSink progress = [&op](const std::string& line) { op.log.progress(line); };
  std::optional<DispenseResult> result;
  {
    StopGuard guard(session->clock());
    try {
      result =
          dispense_refereed(*session, ports, cell, store,
                            DispenseRequest{d.target_mg, strategy, tolerance_mg}, {}, progress);
    } catch (const Aborted& e) {
      const auto all = store.dispenses();
      for (auto it = all.rbegin(); it != all.rend(); ++it) {
        if (it->cell != cell.name) continue;
        op.log.progress(fmt::format("dispense {} recorded {}: {}", it->id,
                                    store::to_string(it->state), it->message));
        break;
      }
      throw;
    }
  }
  const DispenseResult& r = *result;
  op.log.info(to_json(r));
  if (d.json)
    std::printf("%s\n", to_json(r).c_str());
  else
    print_summary(r);
  std::fflush(stdout);
  if (!r.within_tolerance) throw CellFault("the dispense missed its tolerance: " + r.message);
}

/// The store and model parts of `granular status`: each reported on its own.
void add_store_parts(const CellBackends& backends, const CommonOptions& o, const CellConfig& cell,
                     std::vector<PartStatus>& parts) {
  std::optional<store::TrialStore> store;
  const std::filesystem::path path =
      o.store_file.empty() ? store::default_store_path() : std::filesystem::path(o.store_file);
  try {
    store.emplace(path);
    const auto n = [&](store::TrialKind k) {
      return store->trial_count(k, cell.name, cell.material.name);
    };
    parts.push_back(
        {"store", true,
         fmt::format("{}: {} scoop, {} pour, {} stroke, {} shake trials for {} / {}; "
                     "{} unfinished dispense(s){}",
                     path.string(), n(store::TrialKind::scoop), n(store::TrialKind::pour),
                     n(store::TrialKind::stroke), n(store::TrialKind::shake), cell.name,
                     cell.material.name, store->unfinished_dispenses().size(),
                     last_dispense_aborted(*store, cell.name)
                         ? "; the last dispense was aborted (the next one empties "
                           "the scoop first)"
                         : "")});
  } catch (const std::exception& e) {
    parts.push_back({"store", false, fmt::format("{}: {}", path.string(), e.what())});
    parts.push_back({"models", false, "no store"});
    return;
  }
  try {
    if (!backends.make_models) throw CellFault("this build has no models");
    const auto models = backends.make_models(*store, cell);
    const bool scoop = models->scoop().ready(), pour = models->pour().ready();
    const auto choice = store->model_choice(cell.name, cell.material.name);
    std::string fitted;
    if (choice && choice->transfer)
      fitted = choice->transferred_from.empty()
                   ? "; fitted with transfer (no other material had enough trials)"
                   : "; fitted with transfer from " + choice->transferred_from;
    parts.push_back({"models", scoop && pour,
                     fmt::format("scoop model {}, pour model {}{}{}", scoop ? "ready" : "NOT ready",
                                 pour ? "ready" : "NOT ready", fitted,
                                 scoop && pour ? ""
                                               : " (run `granular train`, or a dispense "
                                                 "trains on first use)")});
  } catch (const std::exception& e) {
    parts.push_back({"models", false, e.what()});
  }
}

void run_status(const CellBackends& backends, const CommonOptions& o) {
  const CellConfig config = load_config(o);
  std::vector<PartStatus> parts;
  CellConfig cell = config;
  if (config.simulated()) {
    std::unique_ptr<CellSession> session = open_session(backends, config, o);
    cell = session->config();
    std::string detail;
    for (const auto& [key, value] : session->status())
      detail += fmt::format("{}{}: {}", detail.empty() ? "" : "; ", key, value);
    parts.push_back({"cell", true, detail});
  } else {
    if (o.container_mg || !o.material.empty() || o.seed || !o.mismatches.empty())
      throw UsageError(
          "--container, --material, --seed and --mismatch apply to the simulated cell only (cell "
          "file " +
          o.cell_file + " is a hardware cell)");
    if (!backends.probe_hardware) throw CellFault("this build has no drivers for a hardware cell");
    parts = backends.probe_hardware(config);
  }
  add_store_parts(backends, o, cell, parts);
  std::printf("cell: %s (%s)\n", cell.name.c_str(), cell.kind.c_str());
  std::string down;
  for (const PartStatus& p : parts) {
    std::printf("%s: %s: %s\n", p.part.c_str(), p.ready ? "ready" : "NOT READY", p.detail.c_str());
    if (!p.ready) down += (down.empty() ? "" : ", ") + p.part;
  }
  std::fflush(stdout);
  if (!down.empty()) throw CellFault("not ready: " + down);
}

void run_train(const CellBackends& backends, const CommonOptions& o, int trials, bool refit_only,
               bool transfer) {
  if (trials < 0 || trials > 100000) throw UsageError("--trials must be in 0..100000");
  const CellConfig config = load_config(o);
  Operation op("train", o, config, false);
  store::TrialStore store = open_store(o);
  if (!refit_only && trials > 0) {
    confirm(o, config, fmt::format("{} training cycles will move the arm", trials), &op.log);
    train(backends, config, o, store, trials, op.log);
  }
  if (!backends.make_models) throw CellFault("this build has no models");
  CellConfig cell = config;
  if (config.simulated() && !o.material.empty()) {
    // The material name comes from the simulated cell's preset.
    cell = open_session(backends, config, o)->config();
  }
  // The choice is kept in the store (per cell and material): every later command that fits
  // these models (dispense, serve, bench, status) fits them the same way.
  // The models are fitted once, as recorded (with a prior from the store's other materials
  // on this cell under --transfer); the record then names what they were transferred from.
  store::ModelChoice choice;
  choice.transfer = transfer;
  store.record_model_choice(cell.name, cell.material.name, choice);
  const std::unique_ptr<ModelSet> models = backends.make_models(store, cell);
  std::string transferred;
  if (transfer) {
    const supervisor::TransferInfo info = models->transfer_info();
    for (const auto& [name, summary] : {std::pair{"scoop", &info.scoop}, {"pour", &info.pour}})
      if (!summary->empty()) transferred += fmt::format("{} model: {}\n", name, *summary);
    choice.transferred_from = info.sources;
    store.record_model_choice(cell.name, cell.material.name, choice);
  }
  std::printf(
      "%zu scoop, %zu pour, %zu stroke, %zu shake trials for %s / %s; models %s\n",
      store.trial_count(store::TrialKind::scoop, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::pour, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::stroke, cell.name, cell.material.name),
      store.trial_count(store::TrialKind::shake, cell.name, cell.material.name), cell.name.c_str(),
      cell.material.name.c_str(),
      models->scoop().ready() && models->pour().ready() ? "ready" : "NOT ready (too few trials)");
  std::printf("%s", transferred.c_str());
}

void run_stop(const std::string& cell_file, const std::string& request) {
  if (request != "stop" && request != "status")
    throw UsageError("--request must be stop or status, not " + request);
  const CellConfig config = load_cell_file(cell_file);
  if (config.simulated())
    throw UsageError("cell file " + cell_file +
                     " is a simulated cell: only a hardware cell's granular has a control "
                     "socket (stop a simulated run with Ctrl-C)");
  const std::string answer = control_request(control_socket_path(config.name), request);
  if (answer.rfind("ok", 0) != 0) throw UsageError("the running granular refused: " + answer);
  std::printf("%s\n", answer.c_str());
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
    cmd->add_option("--target", d->target_mg, "Target mass, mg (5-200 by default)")->required();
    cmd->add_option("--tolerance-mg", d->tolerance_mg,
                    "+/- around the target that counts as a hit, mg (0.2-5; default: the cell "
                    "file's tolerance_mg, 1 on the built-in simulated cell)");
    cmd->add_option("--strategy", d->strategy,
                    "gpr (default), baseline, baseline-saturate, gpr-no-pour, or oracle (simulated "
                    "cell only); see docs/evaluation.md");
    cmd->add_flag("--json", d->json, "Print one JSON object with the result");
    cmd->add_option(
        "--train-trials", d->train_trials,
        "Training cycles collected on first use when no models exist (default 100; up to "
        "twice as many while a model still lacks its trials)");
    add_cell_options(cmd, *o, true, mismatch_names);
    add_operation_options(cmd, *o);
    auto scoop_model = std::make_shared<std::string>();
    cmd->add_option("--scoop-model", *scoop_model, scoop_model_help(*shared_backends));
    cmd->callback([shared_backends, o, d, scoop_model] {
      run_dispense(with_scoop_model(*shared_backends, *scoop_model), *o, *d);
    });
  }
  {
    auto o = std::make_shared<CommonOptions>();
    CLI::App* cmd = app.add_subcommand(
        "status",
        "Each part of the cell on its own: board (firmware, calibration flag, fault counters), "
        "robot (EGM session), camera, store and models; exit 0 only when all are ready");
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
    auto transfer = std::make_shared<bool>(false);
    cmd->add_flag("--transfer", *transfer,
                  "Fit the GPR models with a prior learned from the store's other materials on "
                  "this cell (for a new material with few trials, e.g. --trials 20); prints "
                  "what each model was transferred from");
    add_cell_options(cmd, *o, true, mismatch_names);
    add_operation_options(cmd, *o);
    auto scoop_model = std::make_shared<std::string>();
    cmd->add_option("--scoop-model", *scoop_model,
                    scoop_model_help(*shared_backends) +
                        "; the models fitted after training (every scoop trial records the "
                        "inputs of both)");
    cmd->callback([shared_backends, o, trials, refit, scoop_model, transfer] {
      run_train(with_scoop_model(*shared_backends, *scoop_model), *o, *trials, *refit, *transfer);
    });
  }
  {
    auto cell_file = std::make_shared<std::string>();
    auto request = std::make_shared<std::string>("stop");
    CLI::App* cmd = app.add_subcommand(
        "stop",
        "Stop the granular that operates a hardware cell (from another terminal): as Ctrl-C "
        "there, the motor off, the arm held, the dispense recorded aborted");
    cmd->add_option("--cell", *cell_file, "The cell file the running granular uses")->required();
    cmd->add_option("--request", *request, "The control request to send: stop (default) or status");
    cmd->callback([cell_file, request] { run_stop(*cell_file, *request); });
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
