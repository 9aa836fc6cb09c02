#pragma once
// The bench: runs a suite of dispensing requests with one or more strategies and summarises
// them the way the paper's section 8 does (within-tolerance rate, t_o = t_p + t_s + t_d,
// improvement over each comparison strategy, ratio to the oracle). Accuracy is scored by the
// world's truth wherever the runner has it (the simulated cell), the scale's view beside it.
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

/// The content of a strategy's trial store at a moment: TrialStore::trials_sha256 and the
/// number of trials.
struct StoreDigest {
  std::string sha256;
  std::size_t trials = 0;
};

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
  /// The content of the store the strategy learns in, if the runner keeps one per strategy.
  virtual std::optional<StoreDigest> digest(Strategy /*strategy*/) { return std::nullopt; }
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
  /// How accuracy was scored: "truth" when every completed run has the world's
  /// true_dispensed_mg, else "scale".
  std::string scored_by = "truth";
  int within_tolerance = 0;            ///< |true dispensed - target| <= tolerance (or by scale)
  double within_tolerance_rate = 0.0;  ///< within / runs (a failed run counts as a miss)
  double mean_abs_error_mg = 0.0;      ///< over the completed runs, by truth (or by scale)
  double max_abs_error_mg = 0.0;
  // The scale's own view of the same runs (what the supervisor reported).
  int scale_within_tolerance = 0;
  double scale_within_tolerance_rate = 0.0;
  double scale_mean_abs_error_mg = 0.0;
  double scale_max_abs_error_mg = 0.0;
  // Means over the completed runs; NaN when none completed.
  double mean_t_o_s = 0.0, median_t_o_s = 0.0, mean_t_p_s = 0.0, mean_t_s_s = 0.0, mean_t_d_s = 0.0;
};

struct BenchReport {
  std::vector<BenchRow> rows;  ///< in the order run: request, then seed, then strategy
  std::vector<Strategy> strategies;
  std::map<Strategy, StrategySummary> summary;
  /// Each strategy's store at the start and at the end (runners with a store per strategy).
  std::map<Strategy, StoreDigest> store_before, store_after;
  /// Per comparison strategy c that ran with gpr (supervisor::is_comparison):
  /// (mean t_o c - mean t_o gpr) / mean t_o c.
  std::map<Strategy, double> improvement_vs;
  /// The comparison strategy with the least mean t_o among those that ran (the strongest
  /// baseline), if any.
  std::optional<Strategy> strongest_comparison;
  /// improvement_vs[baseline]; empty unless both ran.
  std::optional<double> improvement_vs_baseline;
  /// mean t_o gpr / mean t_o oracle; empty unless both ran.
  std::optional<double> ratio_to_oracle;
};

/// The run is within tolerance by the world's truth where the row has it, else by the scale.
[[nodiscard]] bool within_by_truth(const BenchRow& row);
/// The row's error by truth (true dispensed - target) where it has it, else by the scale.
[[nodiscard]] double truth_error_mg(const BenchRow& row);

/// Called before each run with (runs done, runs in all, the row about to run).
using BenchProgress = std::function<void(int done, int total, const BenchRow& next)>;

struct BenchOptions {
  std::vector<Strategy> strategies{Strategy::gpr, Strategy::baseline};
  /// Each request runs with seeds request.seed + k * seed_stride for k in 0..seeds-1.
  int seeds = 1;
  std::uint64_t seed_stride = std::uint64_t{1} << 44;  ///< seed_streams.hpp kReplicateStride
  /// Strategies run on this many threads at once (each strategy's runs stay in order on one
  /// thread: the runner keeps them independent). The rows and summaries do not depend on it.
  int jobs = 1;
};

/// Runs every request of `suite` with every strategy and seed on `runner` and summarises.
/// Throws granular::UsageError if the suite is empty, no strategy is given, a strategy is
/// repeated, seeds < 1 or jobs < 1. Exceptions of the runner other than CellFault/UsageError/
/// std::runtime_error propagate.
[[nodiscard]] BenchReport run_bench(RequestRunner& runner, const std::vector<BenchRequest>& suite,
                                    const BenchOptions& options,
                                    const BenchProgress& progress = {});

/// Fills report.summary, improvement_vs, strongest_comparison, improvement_vs_baseline and
/// ratio_to_oracle from report.rows.
void summarise(BenchReport& report);

/// The per-request improvement of gpr over `other` for request index `index` (mean over
/// its seeds); empty unless both completed.
[[nodiscard]] std::optional<double> request_improvement(const BenchReport& report, int index,
                                                        Strategy other = Strategy::baseline);

/// The `granular bench --json` object: keys strategies (per strategy name: runs, completed,
/// scored_by, within_tolerance_rate, mean_abs_error_mg, max_abs_error_mg (by truth),
/// scale_within_tolerance_rate, scale_mean_abs_error_mg, scale_max_abs_error_mg, mean_t_o_s,
/// median_t_o_s, mean_t_p_s, mean_t_s_s, mean_t_d_s, store_sha256_before/after,
/// store_trials_before/after), improvement_vs (per comparison strategy), strongest_baseline,
/// improvement_vs_baseline, improvement_vs_strongest, ratio_to_oracle (numbers, or null when
/// not computed) and requests (one object per row: within_tolerance by truth,
/// scale_within_tolerance by the scale). NaN is written as null.
[[nodiscard]] std::string to_json(const BenchReport& report);

/// The human-readable tables: per request and strategy, then per strategy, then the
/// improvement and ratio lines.
[[nodiscard]] std::string to_text(const BenchReport& report);

/// Parses "gpr,baseline,oracle" (any subset of the strategies, in the given order; "all"
/// for every one). Throws UsageError for an
/// unknown or repeated name or an empty list.
[[nodiscard]] std::vector<Strategy> parse_strategies(const std::string& list);

}  // namespace granular::eval
