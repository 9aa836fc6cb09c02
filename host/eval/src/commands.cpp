#include "granular/eval/commands.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "granular/common/errors.hpp"
#include "granular/eval/bench.hpp"
#include "granular/eval/progress_bar.hpp"
#include "granular/eval/report.hpp"
#include "granular/eval/simulated_runner.hpp"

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
};

/// A store file that is removed when the bench ends (no --store and no --out).
struct TemporaryStore {
  std::filesystem::path path;
  ~TemporaryStore() {
    if (path.empty()) return;
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"})
      std::filesystem::remove(path.string() + suffix, ec);
  }
};

void run(const supervisor::CellBackends& backends, const BenchOptionsCli& o) {
  const auto suite = load_suite(o.suite);
  BenchOptions options;
  options.strategies = parse_strategies(o.strategies);
  if (o.seeds < 1 || o.seeds > 1000)
    throw UsageError(fmt::format("--seeds {}: must be 1..1000", o.seeds));
  options.seeds = o.seeds;
  if (o.train_trials < 1) throw UsageError("--train-trials must be at least 1");
  const supervisor::CellConfig config = o.cell_file.empty()
                                            ? supervisor::builtin_simulated_cell()
                                            : supervisor::load_cell_file(o.cell_file);
  if (!config.simulated())
    throw UsageError("granular bench runs on the in-process simulated cell; cell file " +
                     o.cell_file + " is a " + config.kind + " cell");
  for (const auto& r : suite) {
    if (r.target_mg < config.limits.min_target_mg || r.target_mg > config.limits.max_target_mg)
      throw UsageError(fmt::format("suite request {}: target {} mg is outside the cell's {}-{} mg",
                                   r.index, r.target_mg, config.limits.min_target_mg,
                                   config.limits.max_target_mg));
    if (r.container_mg > 100000)
      throw UsageError(fmt::format("suite request {}: container {} mg is more than 100000 mg",
                                   r.index, r.container_mg));
  }
  std::filesystem::path out_dir;
  if (!o.out_dir.empty()) {
    out_dir = o.out_dir;
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec || !std::filesystem::is_directory(out_dir))
      throw UsageError("--out " + o.out_dir + ": cannot create the directory");
  }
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

  if (o.json)
    std::printf("%s\n", to_json(report).c_str());
  else
    std::fputs(to_text(report).c_str(), stdout);
  std::fflush(stdout);

  if (!out_dir.empty()) {
    ReportInputs inputs;
    inputs.suite_name = o.suite;
    inputs.cell = runner.cell();
    inputs.paper_suite = o.suite == "paper";
    const ModelEvaluation evaluation =
        backends.make_models ? evaluate_models(runner.store(), runner.cell(), backends.make_models)
                             : ModelEvaluation{};
    write_report(out_dir, report, evaluation, inputs, suite);
    if (!o.json) std::printf("\nreport: %s\n", (out_dir / "report.html").c_str());
  }
}

}  // namespace

void add_eval_commands(CLI::App& app, supervisor::CellBackends backends) {
  auto shared_backends = std::make_shared<supervisor::CellBackends>(std::move(backends));
  auto o = std::make_shared<BenchOptionsCli>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Run a suite of dispensing requests on the simulated cell and compare strategies");
  cmd->add_option(
         "--suite", o->suite,
         "CSV file (columns target_mg,container_mg,seed), 'paper' (Table 3) or random:N[:SEED]")
      ->required();
  cmd->add_option("--strategy", o->strategies,
                  "Comma-separated strategies: gpr,baseline,oracle (default gpr,baseline)");
  cmd->add_option("--material", o->material, "Material preset name or preset YAML file");
  cmd->add_option("--seeds", o->seeds,
                  "Worlds per request (seeds seed, seed+1000003, ...; default 1)");
  cmd->add_flag("--json", o->json, "Print one JSON object instead of the tables");
  cmd->add_option("--out", o->out_dir,
                  "Write report.html, bench.json and suite.csv into this directory");
  cmd->add_option("--cell", o->cell_file,
                  "Cell file (a simulated cell); default: the built-in one");
  cmd->add_option("--store", o->store_file,
                  "Trial store to train in and read models from (default: DIR/bench-store.sqlite "
                  "with --out, else a temporary one)");
  cmd->add_option("--train-trials", o->train_trials,
                  "Training cycles collected first when the store has no models (default 100)");
  cmd->callback([shared_backends, o] { run(*shared_backends, *o); });
}

}  // namespace granular::eval
