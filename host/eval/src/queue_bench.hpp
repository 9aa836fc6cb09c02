#pragma once
// The queue bench (internal to host/eval): `granular bench --suite queue:N`.
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"
#include "granular/supervisor/strategy.hpp"

namespace granular::eval {

struct QueueBenchOptions {
  std::string suite;            ///< "queue:N"
  std::string cell_file;        ///< empty: the built-in simulated cell (one target position)
  supervisor::CellConfig cell;  ///< what cell_file holds (a simulated cell)
  std::string store_file;       ///< trained in when it has no models; empty: a temporary one
  supervisor::Strategy strategy = supervisor::Strategy::gpr;
  int train_trials = 100;
  std::uint64_t train_seed = 1;
  std::uint64_t seed = 1;  ///< the world's seed and the vials' targets
  std::string software_version;
  /// The source's mass at the start, mg; none: the doses' total, the reserve and 2000 mg.
  std::optional<double> source_mg;
};

struct QueueDose {
  std::string sample_id;
  int position = 0;
  double target_mg = 0;
  std::optional<double> dispensed_mg, true_mg;
  std::string state;
  double cell_s = 0;
  bool within_by_truth = false, within_by_scale = false;
};

struct QueueBenchResult {
  int doses = 0;
  double source_mg = 0;  ///< in the source at the start
  double cell_s = 0;     ///< the cell's (simulated) time from the first job to the last
  double wall_s = 0;
  int within_by_truth = 0, within_by_scale = 0;
  std::size_t records = 0;
  bool records_verified = false;
  std::string records_problem;
  std::vector<QueueDose> rows;
};

/// True for "queue:N"; throws UsageError for "queue:" with a bad N.
[[nodiscard]] bool is_queue_suite(const std::string& suite);
/// Trains the store if needed, starts a dosing server on the simulated cell (the source holds
/// options.source_mg, by default the queue's total plus the reserve plus 2 g), posts N jobs
/// (targets uniform in the cell's range, vial i at target position i mod the rack's size) and waits
/// for them; then verifies the records. Throws UsageError (a source_mg under the doses' total and
/// the reserve, or over 100000 mg, before anything runs), CellFault.
[[nodiscard]] QueueBenchResult run_queue_bench(const supervisor::CellBackends& backends,
                                               const QueueBenchOptions& options);
[[nodiscard]] std::string to_text(const QueueBenchResult& result);
[[nodiscard]] nlohmann::json to_json(const QueueBenchResult& result);

}  // namespace granular::eval
