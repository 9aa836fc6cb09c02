// `granular bench --suite transfer:N`: what the transfer prior buys a new material. See
// transfer_bench.hpp; docs/evaluation.md ("A new material in few cycles").
#include "granular/eval/transfer_bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/simulated_runner.hpp"
#include "granular/eval/suite.hpp"
#include "granular/eval/svg.hpp"

namespace granular::eval {

namespace {

/// Runs task(i) for i in 0..n-1 on `jobs` threads; the first exception is rethrown once all
/// have stopped.
void parallel_for(std::size_t n, int jobs, const std::function<void(std::size_t)>& task) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex m;
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      {
        const std::lock_guard<std::mutex> lock(m);
        if (failure) return;
      }
      try {
        task(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> threads;
  const auto count = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, jobs)), n);
  for (std::size_t t = 1; t < count; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

void remove_store(const std::filesystem::path& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"})
    std::filesystem::remove(path.string() + suffix, ec);
}

SimulatedRunnerOptions runner_options(const TransferBenchOptions& o, const std::string& material,
                                      const std::filesystem::path& store, int trials,
                                      const std::string& lanes) {
  SimulatedRunnerOptions ro;
  ro.cell = o.cell;
  ro.material = material;
  ro.store_path = store;
  ro.train_trials = trials;
  ro.train_seed = o.train_seed;
  ro.lanes_dir = o.work_dir / lanes;
  return ro;
}

/// Trains (if the store's models are not ready) and runs gpr on the suite; an arm whose
/// models are still not ready after the training dispenses nothing and says so.
void run_gpr(SimulatedRunner& runner, const std::vector<BenchRequest>& suite, TransferArm& arm) {
  try {
    runner.prepare({Strategy::gpr});
  } catch (const CellFault& e) {
    arm.trained_cycles = std::max(arm.trained_cycles, runner.trained_cycles());
    arm.ready = false;
    arm.note = e.what();
    arm.summary.runs = static_cast<int>(suite.size());
    arm.summary.mean_t_o_s = std::nan("");
    return;
  }
  arm.trained_cycles = std::max(arm.trained_cycles, runner.trained_cycles());
  arm.ready = true;
  BenchOptions bo;
  bo.strategies = {Strategy::gpr};
  arm.summary = run_bench(runner, suite, bo).summary.at(Strategy::gpr);
}

std::string rate_and_time(const TransferArm& a) {
  if (!a.ready) return "models not ready";
  return fmt::format("{:.0f} % within, mean t_o {:.1f} s", 100.0 * a.summary.within_tolerance_rate,
                     a.summary.mean_t_o_s);
}

}  // namespace

std::optional<int> transfer_suite_size(const std::string& suite) {
  return counted_suite(suite, "transfer:", 1000);
}

std::size_t copy_trials_except(const store::TrialStore& from, store::TrialStore& to,
                               const std::string& except) {
  std::size_t copied = 0;
  for (const store::TrialRecord& t : from.all_trials()) {
    if (t.material == except) continue;
    store::TrialRecord c = t;
    c.dispense_id.reset();  // the source store's dispenses are not copied
    (void)to.add_trial(c);
    ++copied;
  }
  return copied;
}

TransferBenchResult run_transfer_bench(const supervisor::CellBackends& backends,
                                       const TransferBenchOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
  const int n = transfer_suite_size(o.suite).value_or(0);
  if (n < 1) throw UsageError("the transfer bench needs --suite transfer:N");
  if (o.materials.size() < 2)
    throw UsageError("the transfer bench holds out one material of at least two");
  if (o.trial_counts.empty() || o.source_trials < 1)
    throw UsageError("the transfer bench needs cycle counts of at least 1");
  for (int k : o.trial_counts)
    if (k < 1) throw UsageError(fmt::format("transfer bench: {} cycles: must be at least 1", k));
  if (o.work_dir.empty()) throw UsageError("the transfer bench needs a directory for its stores");
  std::error_code ec;
  std::filesystem::create_directories(o.work_dir, ec);
  if (ec) throw UsageError("cannot create " + o.work_dir.string() + ": " + ec.message());

  SteadyClock wall;
  const std::vector<BenchRequest> suite = transfer_suite(n);
  std::mutex say_mutex;
  auto say = [&](const std::string& line) {
    const std::lock_guard<std::mutex> lock(say_mutex);
    if (progress) progress(line);
  };

  // 1. Every material's own training cycles, in a store of its own (the sources).
  const std::size_t m = o.materials.size();
  std::vector<std::filesystem::path> source(m);
  std::vector<std::string> name(m);
  parallel_for(m, o.jobs, [&](std::size_t i) {
    source[i] = o.work_dir / fmt::format("source-{}.sqlite", i);
    remove_store(source[i]);
    SimulatedRunner runner(backends, runner_options(o, o.materials[i], source[i], o.source_trials,
                                                    fmt::format("source-{}-lanes", i)));
    runner.prepare({Strategy::gpr});
    name[i] = runner.cell().material.name;
    say(fmt::format("{}: {} training cycles as a source", name[i], runner.trained_cycles()));
  });

  // 2. Each material held out after each count of its own cycles, both fits.
  TransferBenchResult r;
  r.suite = o.suite;
  r.requests = n;
  r.source_trials = o.source_trials;
  r.trial_counts = o.trial_counts;
  r.materials = name;
  const std::size_t counts = o.trial_counts.size();
  r.arms.resize(m * counts * 2);
  std::atomic<int> done{0};
  parallel_for(m * counts, o.jobs, [&](std::size_t task) {
    const std::size_t i = task / counts, c = task % counts;
    const int k = o.trial_counts[c];
    const std::filesystem::path path = o.work_dir / fmt::format("heldout-{}-{}.sqlite", i, k);
    remove_store(path);
    std::string sources;
    {
      store::TrialStore start(path);
      for (std::size_t j = 0; j < m; ++j) {
        if (j == i) continue;
        const store::TrialStore from(source[j]);
        const std::size_t copied = copy_trials_except(from, start, name[i]);
        sources += fmt::format("{}{} ({} trials)", sources.empty() ? "" : ", ", name[j], copied);
      }
    }
    TransferArm plain;
    plain.material = name[i];
    plain.trials = k;
    {
      SimulatedRunner runner(backends, runner_options(o, o.materials[i], path, k,
                                                      fmt::format("heldout-{}-{}-plain", i, k)));
      run_gpr(runner, suite, plain);
    }
    {
      store::TrialStore chosen(path);
      chosen.record_model_choice(o.cell.name, name[i], {true, sources, ""});
    }
    TransferArm transferred = plain;
    transferred.transfer = true;
    transferred.summary = {};
    if (plain.ready) {
      // The same store, its models now fitted with the prior (no further cycles: they are ready).
      SimulatedRunner runner(backends, runner_options(o, o.materials[i], path, k,
                                                      fmt::format("heldout-{}-{}-transfer", i, k)));
      run_gpr(runner, suite, transferred);
    } else {
      transferred.summary = plain.summary;
    }
    r.arms[2 * task] = plain;
    r.arms[2 * task + 1] = transferred;
    say(fmt::format("{} after {} cycles ({} run): plain {}; transfer {} ({}/{})", name[i], k,
                    plain.trained_cycles, rate_and_time(plain), rate_and_time(transferred), ++done,
                    m * counts));
  });
  r.wall_s = wall.now_s();
  return r;
}

const TransferArm* find_arm(const TransferBenchResult& r, const std::string& material, int trials,
                            bool transfer) {
  for (const TransferArm& a : r.arms)
    if (a.material == material && a.trials == trials && a.transfer == transfer) return &a;
  return nullptr;
}

std::vector<TransferGoal> transfer_goals(const TransferBenchResult& r) {
  std::vector<TransferGoal> goals;
  for (const std::string& material : r.materials) {
    TransferGoal g{material, std::nullopt, std::nullopt};
    const TransferArm* few = find_arm(r, material, 20, true);
    const TransferArm* many = find_arm(r, material, 100, false);
    if (few && few->ready) g.within_rate = few->summary.within_tolerance_rate;
    if (few && many && few->ready && many->ready && many->summary.mean_t_o_s > 0 &&
        std::isfinite(few->summary.mean_t_o_s))
      g.t_o_ratio = few->summary.mean_t_o_s / many->summary.mean_t_o_s;
    goals.push_back(g);
  }
  return goals;
}

namespace {
nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json to_json(const TransferBenchResult& r) {
  nlohmann::json j = {{"suite", r.suite},
                      {"requests", r.requests},
                      {"source_trials", r.source_trials},
                      {"trial_counts", r.trial_counts},
                      {"materials", r.materials},
                      {"wall_s", r.wall_s},
                      {"arms", nlohmann::json::array()},
                      {"goals", nlohmann::json::array()}};
  for (const TransferArm& a : r.arms)
    j["arms"].push_back({{"material", a.material},
                         {"trials", a.trials},
                         {"trained_cycles", a.trained_cycles},
                         {"transfer", a.transfer},
                         {"ready", a.ready},
                         {"note", a.note},
                         {"runs", a.summary.runs},
                         {"completed", a.summary.completed},
                         {"within_tolerance_rate", a.summary.within_tolerance_rate},
                         {"mean_t_o_s", number_or_null(a.summary.mean_t_o_s)},
                         {"mean_t_s_s", number_or_null(a.summary.mean_t_s_s)},
                         {"mean_abs_error_mg", number_or_null(a.summary.mean_abs_error_mg)}});
  for (const TransferGoal& g : transfer_goals(r))
    j["goals"].push_back(
        {{"material", g.material},
         {"within_tolerance_rate_20_transfer",
          g.within_rate ? nlohmann::json(*g.within_rate) : nlohmann::json(nullptr)},
         {"t_o_ratio_to_100_plain",
          g.t_o_ratio ? nlohmann::json(*g.t_o_ratio) : nlohmann::json(nullptr)},
         {"met", g.met()}});
  return j;
}

std::string to_text(const TransferBenchResult& r) {
  std::string out = fmt::format("{:<22} {:>6} {:>4} {:>9}  {:>10} {:>10}\n", "held-out material",
                                "cycles", "run", "fit", "within", "mean t_o");
  for (const TransferArm& a : r.arms) {
    if (!a.ready) {
      out += fmt::format("{:<22} {:>6} {:>4} {:>9}  models not ready\n", a.material, a.trials,
                         a.trained_cycles, a.transfer ? "transfer" : "plain");
      continue;
    }
    out += fmt::format("{:<22} {:>6} {:>4} {:>9}  {:>8.1f} % {:>8.1f} s\n", a.material, a.trials,
                       a.trained_cycles, a.transfer ? "transfer" : "plain",
                       100.0 * a.summary.within_tolerance_rate, a.summary.mean_t_o_s);
  }
  out += fmt::format(
      "\n{} requests a cell (the transfer stream), sources {} cycles each; goal: with transfer "
      "after 20 cycles 100 % within and mean t_o at most 1.3x the plain fit's after 100\n",
      r.requests, r.source_trials);
  for (const TransferGoal& g : transfer_goals(r))
    out += fmt::format("  {:<22} {} within, t_o ratio {}: {}\n", g.material,
                       g.within_rate ? fmt::format("{:.0f} %", 100.0 * *g.within_rate) : "-",
                       g.t_o_ratio ? fmt::format("{:.2f}", *g.t_o_ratio) : "-",
                       g.met() ? "met" : "not met");
  return out;
}

std::string render_transfer_html(const TransferBenchResult& r) {
  std::string html =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<title>granular transfer bench</title><style>body{font-family:sans-serif;margin:2em}"
      "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;"
      "text-align:right}</style></head><body>\n<h1>A new material in few cycles</h1>\n";
  html += fmt::format(
      "<p>Each material held out in turn: a store with the other materials' {} training cycles "
      "each learns it from its own first cycles, its models fitted plainly and with the prior "
      "transferred from the others; both dispense the same {} requests (gpr, scored by the "
      "world's truth).</p>\n",
      r.source_trials, r.requests);
  html +=
      "<table><tr><th>held-out material</th><th>cycles</th><th>run</th><th>fit</th>"
      "<th>within +/-1 mg</th><th>mean t_o</th><th>mean t_s</th></tr>\n";
  for (const TransferArm& a : r.arms)
    if (!a.ready)
      html += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td colspan=\"3\">{}</td></tr>\n",
          svg::escape(a.material), a.trials, a.trained_cycles, a.transfer ? "transfer" : "plain",
          svg::escape(a.note));
    else
      html += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1f} %</td><td>{:.1f} s</td>"
          "<td>{:.1f} s</td></tr>\n",
          svg::escape(a.material), a.trials, a.trained_cycles, a.transfer ? "transfer" : "plain",
          100.0 * a.summary.within_tolerance_rate, a.summary.mean_t_o_s, a.summary.mean_t_s_s);
  html += "</table>\n<h2>Learning curves</h2>\n";
  for (const std::string& material : r.materials) {
    std::vector<svg::Series> series;
    for (const bool transfer : {false, true}) {
      svg::Series s{
          transfer ? "with transfer" : "plain", transfer ? "#d62728" : "#1f77b4", {}, {}, {}};
      for (int k : r.trial_counts)
        if (const TransferArm* a = find_arm(r, material, k, transfer); a && a->ready) {
          s.x.push_back(k);
          s.y.push_back(a->summary.mean_t_o_s);
        }
      series.push_back(s);
    }
    svg::Axes axes{"transfer-" + material, material + ": mean t_o against its own cycles",
                   "the held-out material's training cycles", "mean t_o, s"};
    html += svg::lines(axes, series) + "\n";
  }
  html += "</body></html>\n";
  return html;
}

}  // namespace granular::eval
