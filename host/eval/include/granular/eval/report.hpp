#pragma once
// The bench report: model evaluation from the trial store (Fig. 10 and the learning curve)
// and the self-contained report.html (inline SVG, no external assets, no script).
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "granular/eval/bench.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::eval {

/// One held-out trial: what happened and what the model fitted without it predicted.
struct ModelPoint {
  double actual_mg = 0, predicted_mg = 0, sd_mg = 0;
};

/// Root-mean-square error of the predictions on the curve's held-out trials, models fitted
/// to the first `training_trials` trials of each kind. NaN when the model was not ready.
struct LearningPoint {
  int training_trials = 0;
  double scoop_rmse_mg = 0, pour_rmse_mg = 0;
  double scoop_mean_sd_mg = 0, pour_mean_sd_mg = 0;
};

struct ModelEvaluation {
  std::vector<ModelPoint> scoop, pour;        ///< Fig. 10: every held-out trial
  std::vector<LearningPoint> curve;           ///< the learning curve, increasing training_trials
  int scoop_training = 0, pour_training = 0;  ///< training trials the Fig. 10 models used
  std::string held_out;                       ///< how Fig. 10's held-out set was chosen (caption)
  std::string curve_held_out;                 ///< the learning curve's held-out set (caption)
};

using MakeModels = std::function<std::unique_ptr<supervisor::ModelSet>(
    const store::TrialStore&, const supervisor::CellConfig&)>;

/// Evaluates the scoop and pour models of `cell` (its name and material) on `store`:
/// trials recorded with training = true are the training set; the held-out set is the
/// trials of the bench's dispenses (training = false), or the last quarter of the training
/// trials if there are fewer than 5 of a kind. Models are built with `make_models` on a
/// temporary store holding only the training subset (so nothing is written to `store`).
/// The learning curve takes every trial of the store in the order recorded, holds out the
/// last quarter and refits to the first 8, 10, 15, 20, 30, 40, 60, 80, ... of the rest.
/// Returns an empty evaluation if there are no training trials. Throws CellFault if the
/// temporary store cannot be made.
[[nodiscard]] ModelEvaluation evaluate_models(const store::TrialStore& store,
                                              const supervisor::CellConfig& cell,
                                              const MakeModels& make_models);

/// One scoop model's held-out check (Fig. 10's split: fitted to the training trials,
/// predicting the held-out scoops into an empty scoop from their stored inputs).
struct ScoopModelCheck {
  std::string name;  ///< the scoop model (CellBackends::scoop_models)
  int training = 0, held_out = 0;
  double rmse_mg = 0.0, mean_sd_mg = 0.0;  ///< NaN when the model was not ready
  std::string held_out_set;                ///< how the held-out set was chosen
};

/// Every scoop model of `backends` (scoop_models) checked on `store` as evaluate_models
/// does; empty without training trials. Nothing is written to `store`.
[[nodiscard]] std::vector<ScoopModelCheck> check_scoop_models(
    const store::TrialStore& store, const supervisor::CellConfig& cell,
    const supervisor::CellBackends& backends);

struct ReportInputs {
  std::string suite_name;               ///< what --suite said
  supervisor::CellConfig cell;          ///< the cell as in force (name, material)
  bool paper_suite = false;             ///< show the paper's Table 3 rows beside ours
  std::vector<std::string> mismatches;  ///< the world mismatches the bench ran with
  /// A JSON object describing the run (suite, material, mismatches, strategies, training),
  /// written into bench.json as its "inputs" key; empty: none.
  std::string inputs_json;
};

/// to_json(report) with `inputs_json` (a JSON object, if not empty) as its "inputs" key.
[[nodiscard]] std::string bench_json(const BenchReport& report, const std::string& inputs_json);

/// The report.html text: summary, Table 3 (time breakdown per request and strategy, the
/// paper's values beside them for the paper suite), Fig. 10 (svg ids fig10-scoop,
/// fig10-pour), Fig. 11 (svg id fig11) and the learning curve (svg id learning-curve).
[[nodiscard]] std::string render_report_html(const BenchReport& report,
                                             const ModelEvaluation& models,
                                             const ReportInputs& inputs);

/// Writes dir/report.html, dir/bench.json (bench_json with inputs.inputs_json) and dir/suite.csv,
/// each to a temporary file renamed into place (never half-written). Throws UsageError if dir
/// cannot be written.
void write_report(const std::filesystem::path& dir, const BenchReport& report,
                  const ModelEvaluation& models, const ReportInputs& inputs,
                  const std::vector<BenchRequest>& suite);

/// Writes `text` to `path` through a temporary file in the same directory and a rename.
/// Throws UsageError naming the path on failure (the temporary file is removed).
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace granular::eval
