#include "granular/eval/bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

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
  if (out.empty()) throw UsageError("--strategy: give at least one of gpr, baseline, oracle");
  return out;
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
  BenchReport report;
  report.strategies = options.strategies;
  const int total = static_cast<int>(suite.size() * options.strategies.size()) * options.seeds;
  int done = 0;
  for (const auto& request : suite) {
    for (int k = 0; k < options.seeds; ++k) {
      for (Strategy strategy : options.strategies) {
        BenchRow row;
        row.request = request;
        row.strategy = strategy;
        row.seed = request.seed + static_cast<std::uint64_t>(k) * options.seed_stride;
        if (progress) progress(done, total, row);
        // Wall time of the bench's own cost is measured outside the cell's Clock on purpose:
        // it is a figure about this program, never an input to the cell.
        const auto start = std::chrono::steady_clock::now();
        try {
          row.result = runner.run(request, strategy, row.seed);
          row.completed = true;
        } catch (const std::runtime_error& e) {  // CellFault, UsageError and the like
          row.completed = false;
          row.message = e.what();
        }
        row.wall_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        report.rows.push_back(std::move(row));
        ++done;
      }
    }
  }
  if (progress) progress(done, total, report.rows.back());
  summarise(report);
  return report;
}

void summarise(BenchReport& report) {
  report.summary.clear();
  for (Strategy s : report.strategies) {
    StrategySummary sum;
    std::vector<double> t_o, t_p, t_s, t_d, err;
    for (const auto& row : report.rows) {
      if (row.strategy != s) continue;
      ++sum.runs;
      if (!row.completed) continue;
      ++sum.completed;
      if (row.result.within_tolerance) ++sum.within_tolerance;
      t_o.push_back(row.result.t_o_s);
      t_p.push_back(row.result.t_p_s);
      t_s.push_back(row.result.t_s_s);
      t_d.push_back(row.result.t_d_s);
      err.push_back(std::abs(row.result.error_mg));
    }
    sum.within_tolerance_rate =
        sum.runs ? static_cast<double>(sum.within_tolerance) / sum.runs : kNaN;
    sum.mean_t_o_s = mean(t_o);
    sum.median_t_o_s = median(t_o);
    sum.mean_t_p_s = mean(t_p);
    sum.mean_t_s_s = mean(t_s);
    sum.mean_t_d_s = mean(t_d);
    sum.mean_abs_error_mg = mean(err);
    report.summary[s] = sum;
  }
  report.improvement_vs_baseline.reset();
  report.ratio_to_oracle.reset();
  if (ran(report, Strategy::gpr) && ran(report, Strategy::baseline)) {
    const double b = report.summary[Strategy::baseline].mean_t_o_s;
    const double g = report.summary[Strategy::gpr].mean_t_o_s;
    if (b > 0) report.improvement_vs_baseline = (b - g) / b;
  }
  if (ran(report, Strategy::gpr) && ran(report, Strategy::oracle)) {
    const double o = report.summary[Strategy::oracle].mean_t_o_s;
    const double g = report.summary[Strategy::gpr].mean_t_o_s;
    if (o > 0) report.ratio_to_oracle = g / o;
  }
}

std::optional<double> request_improvement(const BenchReport& report, int index) {
  std::vector<double> g, b;
  for (const auto& row : report.rows) {
    if (row.request.index != index || !row.completed) continue;
    if (row.strategy == Strategy::gpr) g.push_back(row.result.t_o_s);
    if (row.strategy == Strategy::baseline) b.push_back(row.result.t_o_s);
  }
  if (g.empty() || b.empty() || !(mean(b) > 0)) return std::nullopt;
  return (mean(b) - mean(g)) / mean(b);
}

std::string to_json(const BenchReport& report) {
  nlohmann::json j;
  nlohmann::json strategies = nlohmann::json::object();
  for (Strategy s : report.strategies) {
    const auto& sum = report.summary.at(s);
    strategies[supervisor::to_string(s)] = {
        {"within_tolerance_rate", number(sum.within_tolerance_rate)},
        {"mean_t_o_s", number(sum.mean_t_o_s)},
        {"median_t_o_s", number(sum.median_t_o_s)},
        {"mean_t_p_s", number(sum.mean_t_p_s)},
        {"mean_t_s_s", number(sum.mean_t_s_s)},
        {"mean_t_d_s", number(sum.mean_t_d_s)},
    };
  }
  j["strategies"] = strategies;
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
        {"within_tolerance", row.completed && r.within_tolerance},
        {"message", row.completed ? r.message : row.message},
    };
    if (row.completed) {
      // The result's own JSON (supervisor::to_json, what `granular dispense --json` prints),
      // of which a row keeps these keys.
      const nlohmann::json result = nlohmann::json::parse(supervisor::to_json(r));
      for (const char* key :
           {"dispensed_mg", "true_dispensed_mg", "error_mg", "case", "t_o_s", "t_p_s", "t_s_s",
            "t_d_s", "t_t_s", "scoops", "pile_strokes", "bulk_pours", "shakes", "portions"})
        o[key] = result.at(key);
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
      "{:>3} {:>7} {:>9} {:>8} {:<8} {:>10} {:>7} {:>4} {:>7} {:>6} {:>6} {:>6} "
      "{:>3} {:>3} {:>4} {:>5}\n",
      "req", "target", "container", "seed", "strategy", "dispensed", "error", "ok", "t_o", "t_p",
      "t_s", "t_d", "sc", "pr", "sh", "impr");
  for (const auto& row : report.rows) {
    const auto& r = row.result;
    std::string impr;
    if (row.strategy == Strategy::gpr) {
      const auto i = request_improvement(report, row.request.index);
      impr = i ? fmt::format("{:.0f}%", 100.0 * *i) : "";
    }
    if (row.completed) {
      out += fmt::format(
          "{:>3} {:>7.1f} {:>9.0f} {:>8} {:<8} {:>10.2f} {:>+7.2f} {:>4} {:>7.1f} "
          "{:>6.1f} {:>6.1f} {:>6.1f} {:>3} {:>3} {:>4} {:>5}\n",
          row.request.index, row.request.target_mg, row.request.container_mg, row.seed,
          supervisor::to_string(row.strategy), r.dispensed_mg, r.error_mg,
          r.within_tolerance ? "yes" : "NO", r.t_o_s, r.t_p_s, r.t_s_s, r.t_d_s, r.scoops,
          r.bulk_pours, r.shakes, impr);
    } else {
      out += fmt::format("{:>3} {:>7.1f} {:>9.0f} {:>8} {:<8} FAILED: {}\n", row.request.index,
                         row.request.target_mg, row.request.container_mg, row.seed,
                         supervisor::to_string(row.strategy), row.message);
    }
  }
  out += "\n";
  out +=
      fmt::format("{:<9} {:>5} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9}\n", "strategy", "runs",
                  "within", "mean t_o", "med t_o", "mean t_p", "mean t_s", "mean t_d", "mean|err|");
  for (Strategy s : report.strategies) {
    const auto& sum = report.summary.at(s);
    out += fmt::format(
        "{:<9} {:>5} {:>8}% {:>9} {:>8} {:>8} {:>8} {:>8} {:>9}\n", supervisor::to_string(s),
        sum.runs, fixed(100.0 * sum.within_tolerance_rate, 1), fixed(sum.mean_t_o_s, 1),
        fixed(sum.median_t_o_s, 1), fixed(sum.mean_t_p_s, 1), fixed(sum.mean_t_s_s, 1),
        fixed(sum.mean_t_d_s, 1), fixed(sum.mean_abs_error_mg, 3));
  }
  if (report.improvement_vs_baseline)
    out += fmt::format(
        "\nimprovement of gpr over baseline (t_baseline - t_gpr) / t_baseline: {:.1f} %\n",
        100.0 * *report.improvement_vs_baseline);
  if (report.ratio_to_oracle)
    out += fmt::format("gpr / oracle (mean t_o): {:.2f}\n", *report.ratio_to_oracle);
  // The means above are over each strategy's completed runs; when runs failed, the same
  // comparison on the requests both completed is the fairer one.
  for (Strategy other : {Strategy::baseline, Strategy::oracle}) {
    if (!report.summary.count(Strategy::gpr) || !report.summary.count(other)) continue;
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
      out += other == Strategy::baseline
                 ? fmt::format(
                       "paired on the {} runs both completed: gpr mean t_o {:.1f} s, baseline "
                       "{:.1f} s, improvement {:.1f} %\n",
                       n, g / n, o / n, 100.0 * (o - g) / o)
                 : fmt::format(
                       "paired on the {} runs both completed: gpr mean t_o {:.1f} s, oracle {:.1f} "
                       "s, gpr / oracle {:.2f}\n",
                       n, g / n, o / n, g / o);
  }
  return out;
}

}  // namespace granular::eval
