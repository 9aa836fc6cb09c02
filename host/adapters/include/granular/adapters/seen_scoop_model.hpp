#pragma once
// The `seen` scoop model: a GP on the paper's inputs (pile score, source mass) and what the
// camera's mass map shows under the planned path (perception's scoop_inputs: the band's
// mass, the lip's height, the length in material), beside the paper's model
// (GprScoopModel), which it falls back to for a view without seen inputs and while the
// store holds fewer than min_trials trials that have them (stores from before they were
// recorded). Selected with `--scoop-model seen` (ScoopModelKind); `paper` is the paper's.
//
// The inverse: the decision is still the pile score the strokes build. The seen inputs move
// with it: from the present view they move along the least-squares slopes of each seen input
// on (score, source mass) over the seen trials, so the min-std inverse (NLopt's augmented
// Lagrangian around L-BFGS, bounded to the scores seen, several starts) runs over the score
// with x(score) = (score, container_mg, seen_now + slope * (score - score_now)).
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "granular/adapters/gpr_models.hpp"
#include "granular/gpr/gp_model.hpp"

namespace granular::adapters {
using supervisor::ScoopView;
using supervisor::SeenInputs;

/// Which scoop model a cell's models use: the paper's inputs or the seen ones.
enum class ScoopModelKind { paper, seen };
/// "paper", "seen".
[[nodiscard]] std::string_view to_string(ScoopModelKind kind);
/// Inverse of to_string(); throws granular::UsageError naming the choices otherwise.
[[nodiscard]] ScoopModelKind scoop_model_kind_from_string(std::string_view name);

/// The GP's input names, in its order.
[[nodiscard]] gpr::ModelSpec seen_scoop_spec();

class SeenScoopModel final : public ScoopModel {
 public:
  explicit SeenScoopModel(GprModelSettings settings = {}) : settings_(settings), paper_(settings) {}
  /// Ready when the paper's model is (the seen one needs a subset of its trials).
  [[nodiscard]] bool ready() const override { return paper_.ready(); }
  /// With a view that has seen inputs and the seen GP fitted: the seen GP at `score`, its
  /// seen inputs moved from the view's (class comment); otherwise the paper's model.
  [[nodiscard]] Prediction predict(double score, double container_mg) const override;
  /// The min-std inverse over the score (class comment); the paper's otherwise.
  [[nodiscard]] double score_for(double desired_mg, double container_mg) const override;
  void add(double score, double container_mg, double scooped_mg) override;
  void set_view(const ScoopView& view) override { view_ = view; }
  [[nodiscard]] Prediction predict_inputs(const ScoopView& in) const override;
  void add_inputs(const ScoopView& in, double scooped_mg) override;
  void refit(const store::TrialStore& store, const std::string& cell, const std::string& material);

  /// The seen GP is fitted (enough trials with seen inputs).
  [[nodiscard]] bool sees() const { return model_.has_value(); }
  /// The seen inputs at `score` from the view (the map the inverse works over); nullopt
  /// without a view with seen inputs or without the seen GP.
  [[nodiscard]] std::optional<SeenInputs> seen_at(double score) const;
  /// The model inputs at `score` from the view (seen_at(); container_mg as given).
  [[nodiscard]] std::optional<std::vector<double>> inputs_at(double score,
                                                             double container_mg) const;
  /// The paper's model it falls back on (nullopt when not ready).
  [[nodiscard]] const std::optional<gpr::GpModel>& paper_model() const { return paper_.model(); }
  /// The seen GP (precondition: sees()).
  [[nodiscard]] const gpr::GpModel& seen_model() const { return *model_; }

 private:
  GprModelSettings settings_;
  GprScoopModel paper_;
  std::optional<gpr::GpModel> model_;
  /// d seen input / d score, one per seen input (least squares with the source mass).
  Eigen::Vector3d slope_per_score_ = Eigen::Vector3d::Zero();
  std::optional<ScoopView> view_;
};

/// The seen scoop model and the paper's pour model, fitted from the store.
class SeenGprModelSet final : public ModelSet {
 public:
  explicit SeenGprModelSet(GprModelSettings settings = {})
      : settings_(settings), scoop_(settings), pour_(settings) {}
  ScoopModel& scoop() override { return scoop_; }
  PourModel& pour() override { return pour_; }
  void refit(const store::TrialStore& store, const std::string& cell,
             const std::string& material) override;
  /// The seen GP's transfer when it is fitted, else the paper's fallback's; the pour's.
  [[nodiscard]] supervisor::TransferInfo transfer_info() const override;

 private:
  GprModelSettings settings_;
  SeenScoopModel scoop_;
  GprPourModel pour_;
};

/// CellBackends::make_models with the scoop model `kind`: paper = make_gpr_models.
std::function<std::unique_ptr<ModelSet>(const store::TrialStore&, const CellConfig&)>
make_models_for(ScoopModelKind kind);

}  // namespace granular::adapters
