#include "granular/eval/bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "granular/common/errors.hpp"

namespace granular::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json number(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}
nlohmann::json number(const std::optional<double>& x) {
  return x ? number(*x) : nlohmann::json(nullptr);
}

bool ran(const BenchReport& r, Strategy s) {
  return r.summary.count(s) && r.summary.at(s).completed > 0;
}

std::string fixed(double x, int decimals) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, decimals) : std::string("-");
}

}  // namespace

std::vector<Strategy> parse_strategies(const std::string& list) {
  if (list == "all") return supervisor::all_strategies();
  std::vector<Strategy> out;
  std::istringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name.empty()) throw UsageError("--strategy '" + list + "': empty name in the list");
    const Strategy s = supervisor::strategy_from_string(name);
    if (std::find(out.begin(), out.end(), s) != out.end())
      throw UsageError("--strategy '" + list + "': " + name + " is given twice");
    out.push_back(s);
  }
  if (out.empty())
    throw UsageError(
        "--strategy: give at least one of gpr, baseline, baseline-saturate, gpr-no-pour, oracle");
  return out;
}

bool within_by_truth(const BenchRow& row) {
  if (!row.completed) return false;
  if (!row.result.true_dispensed_mg) return row.result.within_tolerance;
  return std::abs(truth_error_mg(row)) <= row.result.tolerance_mg;
}

double truth_error_mg(const BenchRow& row) {
  const auto& r = row.result;
  return r.true_dispensed_mg ? *r.true_dispensed_mg - r.target_mg : r.error_mg;
}

BenchReport run_bench(RequestRunner& runner, const std::vector<BenchRequest>& suite,
                      const BenchOptions& options, const BenchProgress& progress) {
  if (suite.empty()) throw UsageError("the suite has no request");
  if (options.strategies.empty()) throw UsageError("no strategy to bench");
  if (std::set<Strategy>(options.strategies.begin(), options.strategies.end()).size() !=
      options.strategies.size())
    throw UsageError("a strategy is given twice");
  if (options.seeds < 1)
    throw UsageError(fmt::format("--seeds {}: must be at least 1", options.seeds));
  if (options.jobs < 1)
    throw UsageError(fmt::format("--jobs {}: must be at least 1", options.jobs));
  BenchReport report;
  report.strategies = options.strategies;
  for (Strategy s : options.strategies)
    if (auto d = runner.digest(s)) report.store_before[s] = *d;

  // The rows in their order (request, seed, strategy), filled in by the strategies' lanes.
  const std::size_t n_strategies = options.strategies.size();
  for (const auto& request : suite)
    for (int k = 0; k < options.seeds; ++k)
      for (Strategy strategy : options.strategies) {
        BenchRow row;
        row.request = request;
        row.strategy = strategy;
        row.seed = request.seed + static_cast<std::uint64_t>(k) * options.seed_stride;
        report.rows.push_back(std::move(row));
      }
  const int total = static_cast<int>(report.rows.size());
  std::mutex progress_mutex;
  int done = 0;
  auto run_lane = [&](std::size_t lane) {
    for (std::size_t i = lane; i < report.rows.size(); i += n_strategies) {
      BenchRow& row = report.rows[i];
      if (progress) {
        const std::lock_guard lock(progress_mutex);
        progress(done, total, row);
      }
      // Wall time of the bench's own cost is measured outside the cell's Clock on purpose:
      // it is a figure about this program, never an input to the cell.
      const auto start = std::chrono::steady_clock::now();
      try {
        row.result = runner.run(row.request, row.strategy, row.seed);
        row.completed = true;
      } catch (const std::runtime_error& e) {  // CellFault, UsageError and the like
        row.completed = false;
        row.message = e.what();
      }
      row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::lock_guard lock(progress_mutex);
      ++done;
    }
  };
  const std::size_t jobs =
      std::min<std::size_t>(static_cast<std::size_t>(options.jobs), n_strategies);
  if (jobs <= 1) {
    for (std::size_t lane = 0; lane < n_strategies; ++lane) run_lane(lane);
  } else {
    // Lanes are handed out to `jobs` threads; an exception other than a runtime_error (a
    // bug) is rethrown here after every thread has ended.
    std::atomic<std::size_t> next_lane{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < jobs; ++t)
      threads.emplace_back([&] {
        try {
          for (std::size_t lane = next_lane++; lane < n_strategies; lane = next_lane++)
            run_lane(lane);
        } catch (...) {
          const std::lock_guard lock(failure_mutex);
          if (!failure) failure = std::current_exception();
        }
      });
    for (auto& t : threads) t.join();
    if (failure) std::rethrow_exception(failure);
  }
  if (progress) progress(done, total, report.rows.back());
  for (Strategy s : options.strategies)
    if (auto d = runner.digest(s)) report.store_after[s] = *d;
  summarise(report);
  return report;
}

void summarise(BenchReport& report) {
  report.summary.clear();
  for (Strategy s : report.strategies) {
    StrategySummary sum;
    std::vector<double> t_o, t_p, t_s, t_d, err, scale_err;
    for (const auto& row : report.rows) {
      if (row.strategy != s) continue;
      ++sum.runs;
      if (!row.completed) continue;
      ++sum.completed;
      if (!row.result.true_dispensed_mg) sum.scored_by = "scale";
      if (within_by_truth(row)) ++sum.within_tolerance;
      if (row.result.within_tolerance) ++sum.scale_within_tolerance;
      t_o.push_back(row.result.t_o_s);
      t_p.push_back(row.result.t_p_s);
      t_s.push_back(row.result.t_s_s);
      t_d.push_back(row.result.t_d_s);
      err.push_back(std::abs(truth_error_mg(row)));
      scale_err.push_back(std::abs(row.result.error_mg));
    }
    auto rate = [&](int n) { return sum.runs ? static_cast<double>(n) / sum.runs : kNaN; };
    auto max_of = [](const std::vector<double>& v) {
      return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
    };
    sum.within_tolerance_rate = rate(sum.within_tolerance);
    sum.scale_within_tolerance_rate = rate(sum.scale_within_tolerance);
    sum.mean_t_o_s = mean(t_o);
    sum.median_t_o_s = median(t_o);
    sum.mean_t_p_s = mean(t_p);
    sum.mean_t_s_s = mean(t_s);
    sum.mean_t_d_s = mean(t_d);
    sum.mean_abs_error_mg = mean(err);
    sum.max_abs_error_mg = max_of(err);
    sum.scale_mean_abs_error_mg = mean(scale_err);
    sum.scale_max_abs_error_mg = max_of(scale_err);
    report.summary[s] = sum;
  }
  report.improvement_vs.clear();
  report.strongest_comparison.reset();
  report.improvement_vs_baseline.reset();
  report.ratio_to_oracle.reset();
  if (!ran(report, Strategy::gpr)) return;
  const double g = report.summary[Strategy::gpr].mean_t_o_s;
  for (Strategy s : report.strategies) {
    if (!supervisor::is_comparison(s) || !ran(report, s)) continue;
    const double c = report.summary[s].mean_t_o_s;
    if (!(c > 0)) continue;
    report.improvement_vs[s] = (c - g) / c;
    if (!report.strongest_comparison || c < report.summary[*report.strongest_comparison].mean_t_o_s)
      report.strongest_comparison = s;
  }
  if (report.improvement_vs.count(Strategy::baseline))
    report.improvement_vs_baseline = report.improvement_vs.at(Strategy::baseline);
  if (ran(report, Strategy::oracle)) {
    const double o = report.summary[Strategy::oracle].mean_t_o_s;
    if (o > 0) report.ratio_to_oracle = g / o;
  }
}

std::optional<double> request_improvement(const BenchReport& report, int index, Strategy other) {
  std::vector<double> g, b;
  for (const auto& row : report.rows) {
    if (row.request.index != index || !row.completed) continue;
    if (row.strategy == Strategy::gpr) g.push_back(row.result.t_o_s);
    if (row.strategy == other) b.push_back(row.result.t_o_s);
  }
  if (g.empty() || b.empty() || !(mean(b) > 0)) return std::nullopt;
  return (mean(b) - mean(g)) / mean(b);
}

std::string to_json(const BenchReport& report) {
  nlohmann::json j;
  nlohmann::json strategies = nlohmann::json::object();
  for (Strategy s : report.strategies) {
    const auto& sum = report.summary.at(s);
    nlohmann::json o = {
        {"runs", sum.runs},
        {"completed", sum.completed},
        {"scored_by", sum.scored_by},
        {"within_tolerance_rate", number(sum.within_tolerance_rate)},
        {"mean_abs_error_mg", number(sum.mean_abs_error_mg)},
        {"max_abs_error_mg", number(sum.max_abs_error_mg)},
        {"scale_within_tolerance_rate", number(sum.scale_within_tolerance_rate)},
        {"scale_mean_abs_error_mg", number(sum.scale_mean_abs_error_mg)},
        {"scale_max_abs_error_mg", number(sum.scale_max_abs_error_mg)},
        {"mean_t_o_s", number(sum.mean_t_o_s)},
        {"median_t_o_s", number(sum.median_t_o_s)},
        {"mean_t_p_s", number(sum.mean_t_p_s)},
        {"mean_t_s_s", number(sum.mean_t_s_s)},
        {"mean_t_d_s", number(sum.mean_t_d_s)},
    };
    if (report.store_before.count(s)) {
      o["store_sha256_before"] = report.store_before.at(s).sha256;
      o["store_trials_before"] = report.store_before.at(s).trials;
    }
    if (report.store_after.count(s)) {
      o["store_sha256_after"] = report.store_after.at(s).sha256;
      o["store_trials_after"] = report.store_after.at(s).trials;
    }
    strategies[supervisor::to_string(s)] = o;
  }
  j["strategies"] = strategies;
  nlohmann::json improvement = nlohmann::json::object();
  for (const auto& [s, value] : report.improvement_vs)
    improvement[supervisor::to_string(s)] = number(value);
  j["improvement_vs"] = improvement;
  j["strongest_baseline"] =
      report.strongest_comparison
          ? nlohmann::json(supervisor::to_string(*report.strongest_comparison))
          : nlohmann::json(nullptr);
  j["improvement_vs_strongest"] =
      report.strongest_comparison ? number(report.improvement_vs.at(*report.strongest_comparison))
                                  : nlohmann::json(nullptr);
  j["improvement_vs_baseline"] = number(report.improvement_vs_baseline);
  j["ratio_to_oracle"] = number(report.ratio_to_oracle);
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : report.rows) {
    const auto& r = row.result;
    nlohmann::json o = {
        {"request", row.request.index},
        {"target_mg", row.request.target_mg},
        {"container_mg", row.request.container_mg},
        {"seed", row.seed},
        {"strategy", supervisor::to_string(row.strategy)},
        {"completed", row.completed},
        {"within_tolerance", within_by_truth(row)},
        {"scale_within_tolerance", row.completed && r.within_tolerance},
        {"message", row.completed ? r.message : row.message},
    };
    if (row.completed) {
      // The result's own JSON (supervisor::to_json, what `granular dispense --json` prints),
      // of which a row keeps these keys.
      const nlohmann::json result = nlohmann::json::parse(supervisor::to_json(r));
      for (const char* key : {"tolerance_mg", "dispensed_mg", "true_dispensed_mg", "error_mg",
                              "case", "t_o_s", "t_p_s", "t_s_s", "t_d_s", "t_t_s", "scoops",
                              "pile_strokes", "bulk_pours", "shakes", "portions"})
        o[key] = result.at(key);
      o["true_error_mg"] = number(r.true_dispensed_mg ? truth_error_mg(row) : kNaN);
    }
    o["wall_s"] = number(row.wall_s);
    rows.push_back(o);
  }
  j["requests"] = rows;
  return j.dump(2);
}

std::string to_text(const BenchReport& report) {
  std::string out;
  out += fmt::format(
      "{:>3} {:>7} {:>9} {:>17} {:<17} {:>9} {:>9} {:>7} {:>4} {:>7} {:>6} {:>6} {:>6} "
      "{:>3} {:>3} {:>4} {:>5}\n",
      "req", "target", "container", "seed", "strategy", "dispensed", "true", "error", "ok", "t_o",
      "t_p", "t_s", "t_d", "sc", "pr", "sh", "impr");
  const std::optional<Strategy> versus = report.strongest_comparison;
  for (const auto& row : report.rows) {
    const auto& r = row.result;
    std::string impr;
    if (row.strategy == Strategy::gpr && versus) {
      const auto i = request_improvement(report, row.request.index, *versus);
      impr = i ? fmt::format("{:.0f}%", 100.0 * *i) : "";
    }
    if (row.completed) {
      out += fmt::format(
          "{:>3} {:>7.1f} {:>9.0f} {:>17x} {:<17} {:>9.2f} {:>9} {:>+7.2f} {:>4} {:>7.1f} "
          "{:>6.1f} {:>6.1f} {:>6.1f} {:>3} {:>3} {:>4} {:>5}\n",
          row.request.index, row.request.target_mg, row.request.container_mg, row.seed,
          supervisor::to_string(row.strategy), r.dispensed_mg,
          r.true_dispensed_mg ? fmt::format("{:.2f}", *r.true_dispensed_mg) : "-",
          truth_error_mg(row), within_by_truth(row) ? "yes" : "NO", r.t_o_s, r.t_p_s, r.t_s_s,
          r.t_d_s, r.scoops, r.bulk_pours, r.shakes, impr);
    } else {
      out += fmt::format("{:>3} {:>7.1f} {:>9.0f} {:>17x} {:<17} FAILED: {}\n", row.request.index,
                         row.request.target_mg, row.request.container_mg, row.seed,
                         supervisor::to_string(row.strategy), row.message);
    }
  }
  out += "\n";
  out += fmt::format("{:<17} {:>5} {:>8} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}\n",
                     "strategy", "runs", "within", "mean|err|", "max|err|", "scale ok", "mean t_o",
                     "med t_o", "mean t_p", "mean t_s", "mean t_d");
  for (Strategy s : report.strategies) {
    const auto& sum = report.summary.at(s);
    out +=
        fmt::format("{:<17} {:>5} {:>7}% {:>9} {:>9} {:>8}% {:>9} {:>8} {:>8} {:>8} {:>8}\n",
                    supervisor::to_string(s), sum.runs, fixed(100.0 * sum.within_tolerance_rate, 1),
                    fixed(sum.mean_abs_error_mg, 3), fixed(sum.max_abs_error_mg, 3),
                    fixed(100.0 * sum.scale_within_tolerance_rate, 1), fixed(sum.mean_t_o_s, 1),
                    fixed(sum.median_t_o_s, 1), fixed(sum.mean_t_p_s, 1), fixed(sum.mean_t_s_s, 1),
                    fixed(sum.mean_t_d_s, 1));
  }
  bool truth = true;
  for (Strategy s : report.strategies) truth = truth && report.summary.at(s).scored_by == "truth";
  out += truth ? "(within and |err| by the world's truth; scale ok: the scale's own verdict)\n"
               : "(within and |err| by the scale: this runner has no truth)\n";
  if (!report.improvement_vs.empty()) out += "\n";
  for (const auto& [s, value] : report.improvement_vs)
    out += fmt::format("improvement of gpr over {} (t_{} - t_gpr) / t_{}: {:.1f} %{}\n",
                       supervisor::to_string(s), supervisor::to_string(s), supervisor::to_string(s),
                       100.0 * value, versus && *versus == s ? " (the strongest comparison)" : "");
  if (report.ratio_to_oracle)
    out += fmt::format("gpr / oracle (mean t_o): {:.2f}\n", *report.ratio_to_oracle);
  // The means above are over each strategy's completed runs; when runs failed, the same
  // comparison on the requests both completed is the fairer one.
  for (Strategy other : report.strategies) {
    if (other == Strategy::gpr || !report.summary.count(Strategy::gpr)) continue;
    std::map<std::pair<int, std::uint64_t>, std::pair<double, double>> paired;
    std::map<std::pair<int, std::uint64_t>, int> seen;
    for (const auto& row : report.rows) {
      if (!row.completed || (row.strategy != Strategy::gpr && row.strategy != other)) continue;
      auto& p = paired[{row.request.index, row.seed}];
      (row.strategy == Strategy::gpr ? p.first : p.second) = row.result.t_o_s;
      ++seen[{row.request.index, row.seed}];
    }
    double g = 0, o = 0;
    int n = 0;
    for (const auto& [key, times] : paired)
      if (seen[key] == 2) g += times.first, o += times.second, ++n;
    if (n > 0 && o > 0)
      out += fmt::format(
          "paired on the {} runs both completed: gpr mean t_o {:.1f} s, {} {:.1f} s, {}\n", n,
          g / n, supervisor::to_string(other), o / n,
          other == Strategy::oracle ? fmt::format("gpr / oracle {:.2f}", g / o)
                                    : fmt::format("improvement {:.1f} %", 100.0 * (o - g) / o));
  }
  return out;
}

}  // namespace granular::eval
