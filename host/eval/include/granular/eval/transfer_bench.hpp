#pragma once
// The transfer bench: `granular bench --suite transfer:N`. Each
// material preset is held out in turn: a store holding the other presets' training cycles
// learns the held-out one from a few cycles of its own, its models fitted plainly and with
// the prior transferred from the others (`granular train --transfer`), and both dispense the
// same N requests of the transfer stream.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "granular/eval/bench.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::eval {

struct TransferBenchOptions {
  std::string suite;  ///< "transfer:N"
  supervisor::CellConfig cell = supervisor::builtin_simulated_cell();
  /// The presets held out in turn (and trained as the others' sources); at least two.
  std::vector<std::string> materials;
  /// The held-out material's own training cycles, one arm pair each (increasing).
  std::vector<int> trial_counts{10, 20, 100};
  int source_trials = 100;  ///< training cycles of each source material
  std::uint64_t train_seed = 1;
  int jobs = 1;                    ///< (held-out material, cycles) pairs run at once
  std::filesystem::path work_dir;  ///< the stores (required; made if missing)
};

/// One held-out material after `trials` cycles of its own, with or without transfer.
struct TransferArm {
  std::string material;    ///< the preset's material name
  int trials = 0;          ///< cycles asked for
  int trained_cycles = 0;  ///< cycles run (more than asked while a model lacked its trials)
  bool transfer = false;
  /// The models were ready after the cycles (else nothing was dispensed: `note` says why).
  bool ready = false;
  std::string note;
  StrategySummary summary;  ///< gpr on the suite, scored by truth
};

struct TransferBenchResult {
  std::string suite;
  int requests = 0;
  int source_trials = 0;
  std::vector<int> trial_counts;
  std::vector<std::string> materials;  ///< material names, in the order held out
  std::vector<TransferArm> arms;       ///< per material, per count: plain then transfer
  double wall_s = 0.0;
};

/// The N of "transfer:N" (1-1000); nullopt if `suite` is not a transfer suite. Throws
/// UsageError for "transfer:" with a bad N.
[[nodiscard]] std::optional<int> transfer_suite_size(const std::string& suite);

/// Copies every trial of `from` whose material is not `except` into `to` (the store a
/// held-out material starts from). Returns the number copied.
std::size_t copy_trials_except(const store::TrialStore& from, store::TrialStore& to,
                               const std::string& except);

/// Runs the bench. `progress(line)` after each source store and each arm pair. Throws
/// UsageError (bad options), CellFault (training failed).
[[nodiscard]] TransferBenchResult run_transfer_bench(
    const supervisor::CellBackends& backends, const TransferBenchOptions& options,
    const std::function<void(const std::string&)>& progress = {});

/// The arm of `material` after `trials` cycles, with or without transfer; null if none.
[[nodiscard]] const TransferArm* find_arm(const TransferBenchResult& r, const std::string& material,
                                          int trials, bool transfer);

/// The goal per held-out material: with transfer after 20 cycles, 100 % within by truth and
/// mean t_o at most 1.3x that after 100 cycles without. Empty optionals where an arm is
/// missing.
struct TransferGoal {
  std::string material;
  std::optional<double> within_rate;  ///< with transfer, 20 cycles
  std::optional<double> t_o_ratio;    ///< its mean t_o / the plain 100-cycle arm's
  [[nodiscard]] bool met() const {
    return within_rate && t_o_ratio && *within_rate >= 1.0 && *t_o_ratio <= 1.3;
  }
};
[[nodiscard]] std::vector<TransferGoal> transfer_goals(const TransferBenchResult& r);

[[nodiscard]] nlohmann::json to_json(const TransferBenchResult& r);
[[nodiscard]] std::string to_text(const TransferBenchResult& r);
/// report.html: the table and one learning curve per material (mean t_o and within rate
/// against the held-out material's cycles, with and without transfer).
[[nodiscard]] std::string render_transfer_html(const TransferBenchResult& r);

}  // namespace granular::eval
