#pragma once
// The scoop and pour models of host/gpr behind the supervisor's ScoopModel / PourModel,
// fitted from the trial store. A model is ready once the store has at least
// `min_trials` of its kind for the cell and material.
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "granular/gpr/gp_model.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::adapters {
using supervisor::CellConfig;
using supervisor::ModelSet;
using supervisor::PourModel;
using supervisor::PourParams;
using supervisor::Prediction;
using supervisor::ScoopModel;

struct GprModelSettings {
  std::size_t min_trials = 8;
  int fit_starts = 3;      ///< hyperparameter fit restarts
  int inverse_starts = 2;  ///< local optimisations of the inverse solver
  /// Online updates refit the hyperparameters after this many new trials (0: never).
  std::size_t refit_every = 25;
  /// Transfer from the store's other materials on the same cell (gpr/transfer.hpp): each
  /// other material with at least `transfer_min_source_trials` trials of the kind gets a
  /// model of its own (its newest `transfer_max_source_trials`), and their hyperparameters
  /// and sigmoid mean become the prior of this material's fit. Without such a material the
  /// fit is the plain one. Off by default (`granular train --transfer`).
  bool transfer = false;
  std::size_t transfer_min_source_trials = 20;
  std::size_t transfer_max_source_trials = 300;
};

class GprScoopModel final : public ScoopModel {
 public:
  explicit GprScoopModel(GprModelSettings settings = {}) : settings_(settings) {}
  [[nodiscard]] bool ready() const override { return model_.has_value(); }
  /// Precondition: ready().
  [[nodiscard]] Prediction predict(double score, double container_mg) const override;
  /// The min-std inverse with container_mg fixed; the closest reachable score otherwise.
  [[nodiscard]] double score_for(double desired_mg, double container_mg) const override;
  void add(double score, double container_mg, double scooped_mg) override;
  /// Fits to the store's scoop trials; stays not ready with fewer than min_trials.
  void refit(const store::TrialStore& store, const std::string& cell, const std::string& material);
  /// The fitted model (nullopt when not ready): its transfer() names the sources.
  [[nodiscard]] const std::optional<gpr::GpModel>& model() const { return model_; }

 private:
  GprModelSettings settings_;
  std::optional<gpr::GpModel> model_;
};

class GprPourModel final : public PourModel {
 public:
  explicit GprPourModel(GprModelSettings settings = {}) : settings_(settings) {}
  [[nodiscard]] bool ready() const override { return model_.has_value(); }
  [[nodiscard]] Prediction predict(const PourParams& params, double inscoop_mg) const override;
  /// The min-std inverse with inscoop_mg fixed, angle 30-80 deg, accel within the trials.
  [[nodiscard]] PourParams params_for(double desired_pour_mg, double inscoop_mg) const override;
  void add(const PourParams& params, double inscoop_mg, double poured_mg) override;
  void refit(const store::TrialStore& store, const std::string& cell, const std::string& material);
  [[nodiscard]] const std::optional<gpr::GpModel>& model() const { return model_; }

 private:
  GprModelSettings settings_;
  std::optional<gpr::GpModel> model_;
};

/// Both models, fitted from the store.
class GprModelSet final : public ModelSet {
 public:
  explicit GprModelSet(GprModelSettings settings = {})
      : settings_(settings), scoop_(settings), pour_(settings) {}
  ScoopModel& scoop() override { return scoop_; }
  PourModel& pour() override { return pour_; }
  [[nodiscard]] const GprScoopModel& gpr_scoop() const { return scoop_; }
  [[nodiscard]] const GprPourModel& gpr_pour() const { return pour_; }
  void refit(const store::TrialStore& store, const std::string& cell,
             const std::string& material) override;
  [[nodiscard]] supervisor::TransferInfo transfer_info() const override;

 private:
  GprModelSettings settings_;
  GprScoopModel scoop_;
  GprPourModel pour_;
};

/// The settings the models of `cell`'s material are fitted with: the defaults, with transfer
/// on when the store's model choice for them says so (the last `granular train --transfer`).
[[nodiscard]] GprModelSettings recorded_settings(const store::TrialStore& store,
                                                 const CellConfig& cell);

/// CellBackends::make_models for GPR models: a GprModelSet fitted to the store, with the
/// store's recorded settings (recorded_settings).
std::unique_ptr<ModelSet> make_gpr_models(const store::TrialStore& store, const CellConfig& cell);
/// The same with settings (e.g. transfer on).
std::unique_ptr<GprModelSet> make_gpr_model_set(const store::TrialStore& store,
                                                const CellConfig& cell,
                                                const GprModelSettings& settings);

/// The materials other than `material` with trials of `kind` on `cell`, sorted.
[[nodiscard]] std::vector<std::string> other_materials(const store::TrialStore& store,
                                                       store::TrialKind kind,
                                                       const std::string& cell,
                                                       const std::string& material);

/// The transfer prior learned from other materials' trials (each source: its name and its
/// trials, oldest first), each fitted with `spec`: a source with fewer than
/// `transfer_min_source_trials` is left out, the newest `transfer_max_source_trials` of the
/// others kept. nullopt when none remains.
[[nodiscard]] std::optional<gpr::TransferPrior> transfer_prior_from(
    const gpr::ModelSpec& spec,
    std::vector<std::pair<std::string, std::vector<gpr::Trial>>> sources,
    const GprModelSettings& settings);

/// "transferred from A (100 trials), B (100 trials)" for a transferred model, "not
/// transferred (no other material with enough trials)" when transfer was asked for and
/// found no source, "" otherwise or when the model is not ready.
[[nodiscard]] std::string transfer_summary(const std::optional<gpr::GpModel>& model,
                                           bool transfer_asked);
/// TransferInfo of a scoop and a pour model (null: not fitted) fitted with `transfer_asked`.
[[nodiscard]] supervisor::TransferInfo transfer_info_of(const gpr::GpModel* scoop,
                                                        const gpr::GpModel* pour,
                                                        bool transfer_asked);

}  // namespace granular::adapters
