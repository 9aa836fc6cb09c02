#include "granular/eval/commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "granular/common/errors.hpp"
#include "granular/eval/bench.hpp"
#include "granular/eval/progress_bar.hpp"
#include "granular/eval/report.hpp"
#include "granular/eval/results_tables.hpp"
#include "granular/eval/simulated_runner.hpp"
#include "granular/eval/transfer_bench.hpp"
#include "queue_bench.hpp"

namespace granular::eval {

namespace {

struct BenchOptionsCli {
  std::string suite;
  std::string strategies = "gpr,baseline";
  std::string material;
  int seeds = 1;
  bool json = false;
  std::string out_dir;
  std::string cell_file;
  std::string store_file;
  int train_trials = 100;
  std::uint64_t train_seed = 1;
  std::string mismatches;
  bool list_mismatches = false;
  int jobs = 1;
  std::optional<double> baseline_pile_score;
  std::optional<double> tolerance_mg;
  std::string scoop_model;          ///< what --scoop-model said (empty: the default)
  std::optional<double> source_mg;  ///< --source-mg (the queue suite's source)
};

/// A store file and its strategies' lanes, removed when the bench ends (no --store and no
/// --out).
struct TemporaryStore {
  std::filesystem::path path;
  std::filesystem::path lanes;
  ~TemporaryStore() {
    std::error_code ec;
    if (!lanes.empty()) std::filesystem::remove_all(lanes, ec);
    if (path.empty()) return;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"})
      std::filesystem::remove(path.string() + suffix, ec);
  }
};

/// `--mismatch a,b` or `all`, checked against what the simulated cell offers.
std::vector<std::string> parse_mismatches(const supervisor::CellBackends& backends,
                                          const std::string& list) {
  std::vector<std::string> names;
  if (list.empty()) return names;
  std::string valid;
  for (const auto& m : backends.mismatches) valid += (valid.empty() ? "" : ", ") + m.name;
  std::istringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name == "all") {
      for (const auto& m : backends.mismatches) names.push_back(m.name);
      continue;
    }
    const bool known =
        std::any_of(backends.mismatches.begin(), backends.mismatches.end(),
                    [&](const supervisor::MismatchInfo& m) { return m.name == name; });
    if (!known)
      throw UsageError(fmt::format("--mismatch {}: unknown mismatch '{}' (expected all or {})",
                                   list, name,
                                   valid.empty() ? "none: this build has none" : valid));
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  if (names.empty()) throw UsageError("--mismatch " + list + ": no mismatch named");
  return names;
}

void list_mismatches(const supervisor::CellBackends& backends) {
  for (const auto& m : backends.mismatches) std::printf("%s\n", m.name.c_str());
  std::fflush(stdout);
}

/// The bench's cell: the built-in simulated cell or `cell_file`, which must be a simulated cell.
supervisor::CellConfig load_simulated_cell(const std::string& cell_file) {
  supervisor::CellConfig config = cell_file.empty() ? supervisor::builtin_simulated_cell()
                                                    : supervisor::load_cell_file(cell_file);
  if (!config.simulated())
    throw UsageError("granular bench runs on the in-process simulated cell; cell file " +
                     cell_file + " is a " + config.kind + " cell");
  return config;
}

/// `--out DIR` made (with its parents); empty for none. Throws UsageError if it cannot be.
std::filesystem::path make_out_dir(const std::string& out) {
  if (out.empty()) return {};
  std::filesystem::path dir = out;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw UsageError("--out " + out + ": cannot create the directory");
  return dir;
}

/// `--suite transfer:N`: each of the simulated cell's material presets held out in turn.
void run_transfer(const supervisor::CellBackends& backends, const BenchOptionsCli& o) {
  if (o.tolerance_mg || !o.mismatches.empty() || !o.material.empty() || o.seeds != 1 ||
      !o.store_file.empty() || o.strategies != "gpr,baseline")
    throw UsageError(
        "--suite transfer:N runs gpr on every material preset with the cell's tolerance: "
        "--tolerance-mg, --mismatch, --material, --seeds, --store and --strategy do not apply");
  if (o.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  if (o.jobs < 1 || o.jobs > 64) throw UsageError(fmt::format("--jobs {}: must be 1..64", o.jobs));
  TransferBenchOptions t;
  t.suite = o.suite;
  t.cell = load_simulated_cell(o.cell_file);
  t.materials = backends.materials;
  t.source_trials = o.train_trials;
  t.trial_counts = {10, 20, std::max(20, o.train_trials)};
  if (t.trial_counts.back() == 20) t.trial_counts.pop_back();
  t.train_seed = o.train_seed;
  t.jobs = o.jobs;
  const std::filesystem::path out_dir = make_out_dir(o.out_dir);
  // The stores (one a source material, one a held-out material and count) are scratch.
  struct Scratch {
    std::filesystem::path dir;
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } scratch{std::filesystem::temp_directory_path() /
            fmt::format("granular-transfer-{}", ::getpid())};
  t.work_dir = scratch.dir;
  const TransferBenchResult r = run_transfer_bench(backends, t, [](const std::string& line) {
    std::fprintf(stderr, "granular bench: %s\n", line.c_str());
  });
  const std::string json = to_json(r).dump();
  if (o.json)
    std::printf("%s\n", json.c_str());
  else
    std::fputs(to_text(r).c_str(), stdout);
  std::fflush(stdout);
  if (!out_dir.empty()) {
    write_file_atomically(out_dir / "transfer.json", json + "\n");
    write_file_atomically(out_dir / "report.html", render_transfer_html(r));
    if (!o.json) std::printf("\nreport: %s\n", (out_dir / "report.html").c_str());
  }
}

void run(const supervisor::CellBackends& backends, const BenchOptionsCli& o) {
  if (o.list_mismatches) {
    list_mismatches(backends);
    return;
  }
  if (o.suite.empty()) throw UsageError("--suite is required (or --list-mismatches)");
  if (is_queue_suite(o.suite)) {
    if (o.tolerance_mg)
      throw UsageError("--tolerance-mg: the queue suite's jobs use the cell's tolerance");
    const auto strategies = parse_strategies(o.strategies == "gpr,baseline" ? "gpr" : o.strategies);
    if (strategies.size() != 1) throw UsageError("--suite queue:N runs one --strategy");
    if (o.train_trials < 1) throw UsageError("--train-trials must be at least 1");
    QueueBenchOptions q;
    q.suite = o.suite;
    q.cell_file = o.cell_file;
    q.cell = load_simulated_cell(o.cell_file);
    q.store_file = o.store_file;
    q.strategy = strategies.front();
    q.train_trials = o.train_trials;
    q.train_seed = o.train_seed;
    q.software_version = "bench";
    q.source_mg = o.source_mg;
    const QueueBenchResult r = run_queue_bench(backends, q);
    if (o.json)
      std::printf("%s\n", to_json(r).dump().c_str());
    else
      std::fputs(to_text(r).c_str(), stdout);
    std::fflush(stdout);
    if (!r.records_verified)
      throw CellFault("the dosing records do not verify: " + r.records_problem);
    return;
  }
  if (o.source_mg) throw UsageError("--source-mg applies to the queue suite only");
  if (transfer_suite_size(o.suite)) {
    run_transfer(backends, o);
    return;
  }
  const auto suite = load_suite(o.suite);
  BenchOptions options;
  options.strategies = parse_strategies(o.strategies);
  if (o.jobs < 1 || o.jobs > 64) throw UsageError(fmt::format("--jobs {}: must be 1..64", o.jobs));
  options.jobs = o.jobs;
  const std::vector<std::string> mismatches = parse_mismatches(backends, o.mismatches);
  if (o.baseline_pile_score && !(*o.baseline_pile_score >= 0 && *o.baseline_pile_score <= 10))
    throw UsageError(fmt::format("--baseline-pile-score {}: must be 0..10 (perception's score)",
                                 *o.baseline_pile_score));
  if (o.seeds < 1 || o.seeds > 1000)
    throw UsageError(fmt::format("--seeds {}: must be 1..1000", o.seeds));
  options.seeds = o.seeds;
  if (o.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  const supervisor::CellConfig config = load_simulated_cell(o.cell_file);
  const double tolerance_mg =
      supervisor::resolve_tolerance_mg(o.tolerance_mg, config, "--tolerance-mg");
  for (const auto& r : suite) {
    if (r.target_mg < config.limits.min_target_mg || r.target_mg > config.limits.max_target_mg)
      throw UsageError(fmt::format("suite request {}: target {} mg is outside the cell's {}-{} mg",
                                   r.index, r.target_mg, config.limits.min_target_mg,
                                   config.limits.max_target_mg));
    if (r.container_mg > 100000)
      throw UsageError(fmt::format("suite request {}: container {} mg is more than 100000 mg",
                                   r.index, r.container_mg));
  }
  const std::filesystem::path out_dir = make_out_dir(o.out_dir);
  TemporaryStore temporary;
  std::filesystem::path store_path = o.store_file;
  if (store_path.empty()) {
    if (!out_dir.empty()) {
      store_path = out_dir / "bench-store.sqlite";
    } else {
      temporary.path = std::filesystem::temp_directory_path() /
                       fmt::format("granular-bench-{}.sqlite", ::getpid());
      store_path = temporary.path;
    }
  }
  SimulatedRunnerOptions ro;
  ro.cell = config;
  ro.material = o.material;
  ro.store_path = store_path;
  ro.train_trials = o.train_trials;
  ro.train_seed = o.train_seed;
  ro.mismatches = mismatches;
  if (o.baseline_pile_score) ro.settings.baseline_pile_score = *o.baseline_pile_score;
  ro.tolerance_mg = tolerance_mg;
  if (!out_dir.empty()) {
    ro.lanes_dir = out_dir / "lanes";
  } else if (!temporary.path.empty()) {
    temporary.lanes =
        std::filesystem::temp_directory_path() / fmt::format("granular-bench-{}-lanes", ::getpid());
    ro.lanes_dir = temporary.lanes;
  }
  SimulatedRunner runner(backends, ro);

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  ProgressBar bar(stderr, tty);
  runner.prepare(options.strategies, [&](int done, int total) {
    bar.update(done, total,
               fmt::format("training {} / {}", runner.cell().name, runner.cell().material.name));
  });
  bar.finish();
  if (runner.trained_cycles() > 0)
    std::fprintf(stderr, "granular bench: trained %d cycles first (%d ended in a cell fault)\n",
                 runner.trained_cycles(), runner.failed_cycles());

  BenchReport report =
      run_bench(runner, suite, options, [&](int done, int total, const BenchRow& next) {
        bar.update(done, total,
                   fmt::format("request {} ({} mg from {} mg) {}", next.request.index,
                               next.request.target_mg, next.request.container_mg,
                               supervisor::to_string(next.strategy)));
      });
  bar.finish();

  nlohmann::json described = {
      {"suite", o.suite},
      {"material", o.material},
      {"material_name", runner.cell().material.name},
      {"cell", runner.cell().name},
      {"mismatches", mismatches},
      {"strategies", nlohmann::json::array()},
      {"seeds", o.seeds},
      {"train_trials", o.train_trials},
      {"train_seed", o.train_seed},
      {"trained_cycles", runner.trained_cycles()},
      {"baseline_pile_score", ro.settings.baseline_pile_score},
      {"tolerance_mg", tolerance_mg},
      {"scoop_model", !o.scoop_model.empty()          ? o.scoop_model
                      : backends.scoop_models.empty() ? std::string()
                                                      : backends.scoop_models.front().first},
  };
  for (Strategy s : options.strategies) described["strategies"].push_back(supervisor::to_string(s));
  // Every scoop model on the same split (gpr's store: the training trials, gpr's runs'
  // scoops held out), whichever one the runs used; in bench.json's inputs too.
  std::vector<ScoopModelCheck> checks;
  if (!backends.scoop_models.empty()) {
    const store::TrialStore* checked = runner.lane_store(Strategy::gpr);
    if (!checked) checked = &runner.store();
    checks = check_scoop_models(*checked, runner.cell(), backends);
  }
  described["scoop_model_checks"] = nlohmann::json::array();
  for (const ScoopModelCheck& c : checks)
    described["scoop_model_checks"].push_back(
        {{"scoop_model", c.name},
         {"training", c.training},
         {"held_out", c.held_out},
         {"rmse_mg", std::isfinite(c.rmse_mg) ? nlohmann::json(c.rmse_mg) : nullptr},
         {"mean_sd_mg", std::isfinite(c.mean_sd_mg) ? nlohmann::json(c.mean_sd_mg) : nullptr}});
  const std::string inputs_json = described.dump();
  if (o.json)
    std::printf("%s\n", bench_json(report, inputs_json).c_str());
  else
    std::fputs(to_text(report).c_str(), stdout);
  std::fflush(stdout);
  if (!o.json && !checks.empty()) {
    std::printf("\nscoop models, held out (%s):\n", checks.front().held_out_set.c_str());
    for (const ScoopModelCheck& c : checks)
      std::printf("  %-6s %3d training, %3d held out: RMSE %.1f mg, mean sd %.1f mg\n",
                  c.name.c_str(), c.training, c.held_out, c.rmse_mg, c.mean_sd_mg);
    std::fflush(stdout);
  }

  if (!out_dir.empty()) {
    ReportInputs inputs;
    inputs.suite_name = o.suite;
    inputs.cell = runner.cell();
    inputs.cell.tolerance_mg = tolerance_mg;  // the requests' (the report names it)
    inputs.paper_suite = o.suite == "paper";
    inputs.mismatches = mismatches;
    inputs.inputs_json = inputs_json;
    // The models' evaluation on gpr's own store (the training trials, then gpr's runs' trials
    // held out), else on the trained store.
    const store::TrialStore* evaluated = runner.lane_store(Strategy::gpr);
    if (!evaluated) evaluated = &runner.store();
    const ModelEvaluation evaluation =
        backends.make_models ? evaluate_models(*evaluated, runner.cell(), backends.make_models)
                             : ModelEvaluation{};
    write_report(out_dir, report, evaluation, inputs, suite);
    if (!o.json) std::printf("\nreport: %s\n", (out_dir / "report.html").c_str());
  }
}

struct SweepOptionsCli {
  std::string suite = "tuning:40";
  std::string scores = "2:8:1";
  std::string material;
  std::string out_dir;
  int train_trials = 100;
  int jobs = 1;
  bool json = false;
};

/// "A:B:STEP" or "x,y,z" -> the thresholds, each in 0..10.
std::vector<double> parse_scores(const std::string& text) {
  std::vector<double> out;
  auto number = [&](const std::string& t) {
    double v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc{} || p != t.data() + t.size() || !(v >= 0 && v <= 10))
      throw UsageError("--scores " + text + ": '" + t + "' is not a score in 0..10");
    return v;
  };
  if (std::count(text.begin(), text.end(), ':') == 2) {
    const auto a = text.find(':'), b = text.find(':', a + 1);
    const double lo = number(text.substr(0, a)), hi = number(text.substr(a + 1, b - a - 1));
    const double step = std::stod(text.substr(b + 1));
    if (!(step > 0) || hi < lo) throw UsageError("--scores " + text + ": expected LOW:HIGH:STEP");
    for (int k = 0; lo + k * step <= hi + 1e-9 && k < 101; ++k) out.push_back(lo + k * step);
  } else {
    std::istringstream in(text);
    std::string t;
    while (std::getline(in, t, ',')) out.push_back(number(t));
  }
  if (out.empty() || out.size() > 100)
    throw UsageError("--scores " + text + ": give 1 to 100 thresholds");
  return out;
}

void run_sweep(const supervisor::CellBackends& backends, const SweepOptionsCli& o) {
  const auto suite = load_suite(o.suite);
  const std::vector<double> scores = parse_scores(o.scores);
  if (o.jobs < 1 || o.jobs > 64) throw UsageError(fmt::format("--jobs {}: must be 1..64", o.jobs));
  if (o.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  std::filesystem::path dir = o.out_dir;
  TemporaryStore temporary;
  if (dir.empty()) {
    dir = std::filesystem::temp_directory_path() / fmt::format("granular-sweep-{}", ::getpid());
    temporary.lanes = dir;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out " + dir.string() + ": cannot create the directory");
  // One runner per threshold, all on the one trained store (trained by the first), each
  // with its own lane; the benches then run `jobs` at a time.
  std::vector<std::unique_ptr<SimulatedRunner>> runners;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  ProgressBar bar(stderr, tty);
  for (double score : scores) {
    SimulatedRunnerOptions ro;
    ro.material = o.material;
    ro.store_path = dir / "bench-store.sqlite";
    ro.lanes_dir = dir / "lanes" / fmt::format("score-{:.2f}", score);
    ro.train_trials = o.train_trials;
    ro.settings.baseline_pile_score = score;
    runners.push_back(std::make_unique<SimulatedRunner>(backends, ro));
    runners.back()->prepare({Strategy::baseline},
                            [&](int done, int total) { bar.update(done, total, "training"); });
  }
  bar.finish();
  std::vector<BenchReport> reports(scores.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::mutex mutex;
  std::exception_ptr failure;
  auto work = [&] {
    try {
      for (std::size_t i = next++; i < scores.size(); i = next++) {
        BenchOptions bo;
        bo.strategies = {Strategy::baseline};
        reports[i] = run_bench(*runners[i], suite, bo);
        const std::lock_guard lock(mutex);
        bar.update(++finished, static_cast<int>(scores.size()),
                   fmt::format("threshold {:.2f} done", scores[i]));
      }
    } catch (...) {
      const std::lock_guard lock(mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(o.jobs, static_cast<int>(scores.size())); ++t)
    threads.emplace_back(work);
  for (auto& t : threads) t.join();
  bar.finish();
  if (failure) std::rethrow_exception(failure);

  // The rule: the highest within-tolerance rate by truth, then the least mean t_o.
  std::size_t best = 0;
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < scores.size(); ++i) {
    const auto& s = reports[i].summary.at(Strategy::baseline);
    const auto& b = reports[best].summary.at(Strategy::baseline);
    if (s.within_tolerance_rate > b.within_tolerance_rate ||
        (s.within_tolerance_rate == b.within_tolerance_rate && s.mean_t_o_s < b.mean_t_o_s))
      best = i;
    auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
    rows.push_back({{"score", scores[i]},
                    {"runs", s.runs},
                    {"completed", s.completed},
                    {"within_tolerance_rate", finite(s.within_tolerance_rate)},
                    {"mean_t_o_s", finite(s.mean_t_o_s)},
                    {"mean_t_p_s", finite(s.mean_t_p_s)},
                    {"mean_t_s_s", finite(s.mean_t_s_s)},
                    {"mean_t_d_s", finite(s.mean_t_d_s)},
                    {"max_abs_error_mg", finite(s.max_abs_error_mg)}});
  }
  const nlohmann::json sweep = {
      {"suite", o.suite},
      {"material", o.material},
      {"train_trials", o.train_trials},
      {"rule", "highest within-tolerance rate by truth, then least mean t_o"},
      {"scores", rows},
      {"best_score", scores[best]},
  };
  if (!o.out_dir.empty()) write_file_atomically(dir / "sweep.json", sweep.dump(2) + "\n");
  if (o.json) {
    std::printf("%s\n", sweep.dump(2).c_str());
  } else {
    std::printf("%9s %7s %9s %9s %9s\n", "threshold", "within", "mean t_o", "mean t_p", "mean t_d");
    for (const auto& r : rows)
      std::printf("%9.2f %6.1f%% %9.1f %9.1f %9.1f%s\n", r["score"].get<double>(),
                  100.0 * r["within_tolerance_rate"].get<double>(), r["mean_t_o_s"].get<double>(),
                  r["mean_t_p_s"].get<double>(), r["mean_t_d_s"].get<double>(),
                  r["score"] == scores[best] ? "  <- chosen" : "");
  }
  std::fflush(stdout);
}

void run_results(const std::string& root_text, bool check) {
  const std::filesystem::path root = root_text;
  const ResultSet set = load_results(root / "docs" / "results");
  const auto sections = render_result_tables(set);
  std::vector<std::string> stale;
  for (const char* file : {"README.md", "docs/results.md"}) {
    const std::filesystem::path path = root / file;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw UsageError("cannot read " + path.string());
    std::stringstream text;
    text << in.rdbuf();
    const std::string updated = replace_sections(text.str(), sections, path.string());
    if (updated == text.str()) continue;
    stale.push_back(file);
    if (!check) write_file_atomically(path, updated);
  }
  if (check && !stale.empty()) {
    std::string list;
    for (const auto& f : stale) list += " " + f;
    throw CellFault("the generated tables of" + list +
                    " differ from docs/results/ (run `granular results` to regenerate them)");
  }
  std::printf("%s\n", stale.empty() ? "tables up to date" : (check ? "" : "tables regenerated"));
}

}  // namespace

namespace {

struct ScoopCheckOptions {
  std::string store_file, cell_file, material;
  bool json = false;
};

void run_scoop_check(const supervisor::CellBackends& backends, const ScoopCheckOptions& o) {
  if (o.store_file.empty() || !std::filesystem::exists(o.store_file))
    throw UsageError("--store: '" + o.store_file + "' does not exist");
  supervisor::CellConfig cell = load_simulated_cell(o.cell_file);
  if (!o.material.empty()) cell.material.name = o.material;
  const store::TrialStore store(o.store_file);
  const std::vector<ScoopModelCheck> checks = check_scoop_models(store, cell, backends);
  if (checks.empty())
    throw UsageError(fmt::format("{} has no training scoop trials for {} / {}", o.store_file,
                                 cell.name, cell.material.name));
  if (o.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const ScoopModelCheck& c : checks)
      j.push_back(
          {{"scoop_model", c.name},
           {"training", c.training},
           {"held_out", c.held_out},
           {"rmse_mg", std::isfinite(c.rmse_mg) ? nlohmann::json(c.rmse_mg) : nullptr},
           {"mean_sd_mg", std::isfinite(c.mean_sd_mg) ? nlohmann::json(c.mean_sd_mg) : nullptr}});
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("held out: %s\n", checks.front().held_out_set.c_str());
    for (const ScoopModelCheck& c : checks)
      std::printf("%-6s %3d training, %3d held out: RMSE %.1f mg, mean sd %.1f mg\n",
                  c.name.c_str(), c.training, c.held_out, c.rmse_mg, c.mean_sd_mg);
  }
  std::fflush(stdout);
}

}  // namespace

void add_eval_commands(CLI::App& app, supervisor::CellBackends backends) {
  auto shared_backends = std::make_shared<supervisor::CellBackends>(std::move(backends));
  // `granular model check-store`: beside host/gpr's `model check` of a model file, every
  // scoop model checked on a trial store's held-out scoops.
  const std::vector<CLI::App*> models =
      app.get_subcommands([](CLI::App* a) { return a->get_name() == "model"; });
  if (!models.empty()) {
    CLI::App* model = models.front();
    auto c = std::make_shared<ScoopCheckOptions>();
    CLI::App* check = model->add_subcommand(
        "check-store",
        "Every scoop model (paper, seen) on a trial store: fitted to its training trials, "
        "RMSE and mean predicted sd on its held-out scoops (as the bench report's Fig. 10)");
    check->add_option("--store", c->store_file, "Trial store (SQLite)")->required();
    check->add_option("--cell", c->cell_file, "Cell file (a simulated cell); default: built-in");
    check->add_option("--material", c->material,
                      "Material name of the trials (default: the cell's)");
    check->add_flag("--json", c->json, "Print JSON");
    check->callback([shared_backends, c] { run_scoop_check(*shared_backends, *c); });
  }
  auto o = std::make_shared<BenchOptionsCli>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Run a suite of dispensing requests on the simulated cell and compare strategies");
  cmd->add_option("--suite", o->suite,
                  "CSV file (columns target_mg,container_mg,seed), 'paper' (Table 3), "
                  "random:N[:SEED], heldout:N (the held-out suite), tuning:N[:SEED], "
                  "thin:N[:SEED] (thin sources: 100-200 mg from 1000-1400 mg), small:N[:SEED] "
                  "(small targets: 5-20 mg), queue:N (N vials through the dosing server, one "
                  "strategy: doses per hour) or transfer:N (each material preset held out in "
                  "turn: N requests after 10, 20 and --train-trials cycles of its own, fitted "
                  "plainly and with transfer from the others' --train-trials cycles)");
  cmd->add_option("--tolerance-mg", o->tolerance_mg,
                  "Every request's +/- tolerance, mg (0.2-5; default: the cell's tolerance_mg)");
  cmd->add_option("--strategy", o->strategies,
                  "Comma-separated strategies: gpr, baseline, baseline-saturate, gpr-no-pour, "
                  "oracle, or all (default gpr,baseline); each runs on its own copy of the store");
  cmd->add_option("--material", o->material, "Material preset name or preset YAML file");
  cmd->add_option("--seeds", o->seeds, "Worlds per request (replicates; default 1)");
  cmd->add_option("--mismatch", o->mismatches,
                  "World mismatches, comma-separated, or all: the simulated world disagrees with "
                  "the product's models in these named ways (see --list-mismatches)");
  cmd->add_flag("--list-mismatches", o->list_mismatches,
                "Print the names of the world mismatches, one a line, and exit");
  cmd->add_option("--jobs", o->jobs,
                  "Strategies run on this many threads at once (default 1; results do not "
                  "depend on it)");
  cmd->add_option("--baseline-pile-score", o->baseline_pile_score,
                  "The baseline's fixed pile score threshold, 0-10 (default: the swept value, "
                  "see docs/evaluation.md)");
  cmd->add_flag("--json", o->json, "Print one JSON object instead of the tables");
  cmd->add_option("--out", o->out_dir,
                  "Write report.html, bench.json and suite.csv into this directory (the trained "
                  "store and the strategies' copies of it go there too)");
  cmd->add_option("--cell", o->cell_file,
                  "Cell file (a simulated cell); default: the built-in one");
  cmd->add_option("--store", o->store_file,
                  "Trial store to train in and read models from (default: DIR/bench-store.sqlite "
                  "with --out, else a temporary one); never written by the strategies' runs");
  cmd->add_option("--train-trials", o->train_trials,
                  "Training cycles collected first when the store has no models (default 100)");
  cmd->add_option("--train-seed", o->train_seed,
                  "Seed of the training cycles' worlds (training stream; default 1)");
  cmd->add_option("--source-mg", o->source_mg,
                  "Queue suite: material in the one source at the start, mg (default: what the "
                  "doses take, the cell's reserve and 2000 mg, so the later doses are edge "
                  "cases; a source filled to above the doses, the reserve and the cell's "
                  "edge_case_below_mg keeps every dose a regular one)");
  auto scoop_model = std::make_shared<std::string>();
  cmd->add_option("--scoop-model", *scoop_model,
                  supervisor::scoop_model_help(*shared_backends) +
                      "; the held-out check reports every scoop model");
  cmd->callback([shared_backends, o, scoop_model] {
    BenchOptionsCli options = *o;
    options.scoop_model = *scoop_model;
    run(supervisor::with_scoop_model(*shared_backends, *scoop_model), options);
  });

  auto w = std::make_shared<SweepOptionsCli>();
  CLI::App* sweep = app.add_subcommand(
      "sweep-baseline",
      "Choose the baseline's fixed pile score threshold: run the baseline on a suite once per "
      "threshold and pick the most accurate, then fastest");
  sweep->add_option("--suite", w->suite,
                    "Suite to sweep on (default tuning:40: worlds no evaluation suite uses)");
  sweep->add_option("--scores", w->scores, "Thresholds: LOW:HIGH:STEP or a,b,c (default 2:8:1)");
  sweep->add_option("--material", w->material, "Material preset name or preset YAML file");
  sweep->add_option("--train-trials", w->train_trials,
                    "Training cycles collected first (default 100; the baseline's timing and "
                    "start tilt come from the store)");
  sweep->add_option("--jobs", w->jobs, "Thresholds run on this many threads at once (default 1)");
  sweep->add_option("--out", w->out_dir, "Write DIR/sweep.json (and the store and lanes)");
  sweep->add_flag("--json", w->json, "Print the sweep as JSON");
  sweep->callback([shared_backends, w] { run_sweep(*shared_backends, *w); });

  auto root = std::make_shared<std::string>(".");
  auto check = std::make_shared<bool>(false);
  CLI::App* results = app.add_subcommand(
      "results",
      "Regenerate the tables of README.md and docs/results.md from the bench runs committed in "
      "docs/results/ (or check them)");
  results->add_option("--root", *root, "The repository's top directory (default .)");
  results->add_flag("--check", *check,
                    "Change nothing; exit 1 when a table differs from what the runs give");
  results->callback([root, check] { run_results(*root, *check); });
}

}  // namespace granular::eval
