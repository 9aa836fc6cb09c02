#pragma once
// The bench: runs a suite of dispensing requests with one or more strategies and summarises
// them the way the paper's section 8 does (within-tolerance rate, t_o = t_p + t_s + t_d,
// improvement over the baseline, ratio to the oracle).
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granular/eval/suite.hpp"
#include "granular/supervisor/strategy.hpp"
#include "granular/supervisor/supervisor.hpp"

namespace granular::eval {

using supervisor::DispenseResult;
using supervisor::Strategy;

/// Runs one request on a fresh cell. Implementations: SimulatedRunner (the in-process
/// simulated cell, simulated_runner.hpp) and fakes in tests.
class RequestRunner {
 public:
  virtual ~RequestRunner() = default;
  /// Dispenses request.target_mg with `strategy` from a source holding request.container_mg
  /// in a world seeded with `seed`. Throws granular::CellFault (or UsageError) when the
  /// dispense fails; the bench records that run as failed and goes on.
  virtual DispenseResult run(const BenchRequest& request, Strategy strategy,
                             std::uint64_t seed) = 0;
};

/// One run: a request, a strategy, a seed and what came of it.
struct BenchRow {
  BenchRequest request;
  Strategy strategy = Strategy::gpr;
  std::uint64_t seed = 0;
  bool completed = false;  ///< the runner returned a result (false: it threw)
  DispenseResult result;   ///< meaningful when completed
  std::string message;     ///< the exception's text when not completed
  double wall_s = 0.0;     ///< wall-clock seconds the run took (the bench's cost)
};

struct StrategySummary {
  int runs = 0;
  int completed = 0;
  int within_tolerance = 0;
  double within_tolerance_rate = 0.0;  ///< within / runs (a failed run counts as a miss)
  // Means over the completed runs; NaN when none completed.
  double mean_t_o_s = 0.0, median_t_o_s = 0.0, mean_t_p_s = 0.0, mean_t_s_s = 0.0, mean_t_d_s = 0.0;
  double mean_abs_error_mg = 0.0;
};

struct BenchReport {
  std::vector<BenchRow> rows;  ///< in the order run: request, then seed, then strategy
  std::vector<Strategy> strategies;
  std::map<Strategy, StrategySummary> summary;
  /// (mean t_o baseline - mean t_o gpr) / mean t_o baseline; empty unless both ran.
  std::optional<double> improvement_vs_baseline;
  /// mean t_o gpr / mean t_o oracle; empty unless both ran.
  std::optional<double> ratio_to_oracle;
};

/// Called before each run with (runs done, runs in all, the row about to run).
using BenchProgress = std::function<void(int done, int total, const BenchRow& next)>;

struct BenchOptions {
  std::vector<Strategy> strategies{Strategy::gpr, Strategy::baseline};
  /// Each request runs with seeds request.seed + k * seed_stride for k in 0..seeds-1.
  int seeds = 1;
  std::uint64_t seed_stride = 1000003;
};

/// Runs every request of `suite` with every strategy and seed on `runner` and summarises.
/// Throws granular::UsageError if the suite is empty, no strategy is given, a strategy is
/// repeated, or seeds < 1. Exceptions of the runner other than CellFault/UsageError/
/// std::runtime_error propagate.
[[nodiscard]] BenchReport run_bench(RequestRunner& runner, const std::vector<BenchRequest>& suite,
                                    const BenchOptions& options,
                                    const BenchProgress& progress = {});

/// Fills report.summary, improvement_vs_baseline and ratio_to_oracle from report.rows.
void summarise(BenchReport& report);

/// The per-request improvement of gpr over baseline for request index `index` (mean over
/// its seeds); empty unless both completed.
[[nodiscard]] std::optional<double> request_improvement(const BenchReport& report, int index);

/// The `granular bench --json` object: keys strategies (per strategy name:
/// within_tolerance_rate, mean_t_o_s, median_t_o_s, mean_t_p_s, mean_t_s_s, mean_t_d_s),
/// improvement_vs_baseline, ratio_to_oracle (numbers, or null when not computed) and
/// requests (one object per row). NaN is written as null.
[[nodiscard]] std::string to_json(const BenchReport& report);

/// The human-readable tables: per request and strategy, then per strategy, then the
/// improvement and ratio lines.
[[nodiscard]] std::string to_text(const BenchReport& report);

/// Parses "gpr,baseline,oracle" (any subset, in the given order). Throws UsageError for an
/// unknown or repeated name or an empty list.
[[nodiscard]] std::vector<Strategy> parse_strategies(const std::string& list);

}  // namespace granular::eval
