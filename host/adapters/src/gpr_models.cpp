#include "granular/adapters/gpr_models.hpp"

#include <cmath>
#include <set>

#include "granular/gpr/inverse_solver.hpp"

namespace granular::adapters {

namespace {

std::vector<gpr::Trial> trials_of(const store::TrialStore& store, store::TrialKind kind,
                                  const std::string& cell, const std::string& material) {
  std::vector<gpr::Trial> out;
  for (const auto& t : store.trials(kind, cell, material)) {
    if (kind == store::TrialKind::scoop && !store::is_scoop_into_empty(t)) continue;
    gpr::Trial g;
    if (const auto* scoop = t.get_if<store::ScoopTrial>()) {
      g.inputs = {scoop->score, scoop->container_mg};
      g.outcome_mg = scoop->scooped_mg;
    } else {
      const auto& pour = t.get<store::PourTrial>();
      g.inputs = {pour.angle_deg, pour.accel_factor, pour.inscoop_mg};
      g.outcome_mg = pour.poured_mg;
    }
    bool finite = std::isfinite(g.outcome_mg);
    for (double x : g.inputs) finite = finite && std::isfinite(x);
    if (finite) out.push_back(std::move(g));
  }
  return out;
}

// The prior learned from the store's other materials on `cell` (nullopt when none has
// enough trials of the kind).
std::optional<gpr::TransferPrior> transfer_prior(const store::TrialStore& store,
                                                 store::TrialKind kind, const char* model_kind,
                                                 const std::string& cell,
                                                 const std::string& material,
                                                 const GprModelSettings& s) {
  std::vector<std::pair<std::string, std::vector<gpr::Trial>>> sources;
  for (const std::string& other : other_materials(store, kind, cell, material))
    sources.emplace_back(other, trials_of(store, kind, cell, other));
  return transfer_prior_from(gpr::spec_for_kind(model_kind), std::move(sources), s);
}

std::optional<gpr::GpModel> fit(const char* kind, std::vector<gpr::Trial> trials,
                                const GprModelSettings& s,
                                std::optional<gpr::TransferPrior> transfer = std::nullopt) {
  if (trials.size() < std::max<std::size_t>(2, s.min_trials)) return std::nullopt;
  gpr::FitOptions options;
  options.starts = s.fit_starts;
  gpr::ModelChoices choices;
  choices.transfer = std::move(transfer);
  gpr::GpModel model =
      gpr::GpModel::fit(gpr::spec_for_kind(kind), std::move(trials), choices, options);
  if (s.refit_every > 0) {
    gpr::FitOptions refit;
    refit.starts = 1;
    model.set_refit_schedule(s.refit_every, refit);
  }
  return model;
}

Prediction to_prediction(const gpr::Prediction& p) {
  return {p.mean_mg, p.std_mg};
}

}  // namespace

std::vector<std::string> other_materials(const store::TrialStore& store, store::TrialKind kind,
                                         const std::string& cell, const std::string& material) {
  std::set<std::string> others;
  for (const auto& t : store.all_trials()) {
    if (t.cell == cell && t.material != material && t.kind() == kind) others.insert(t.material);
  }
  return {others.begin(), others.end()};
}

std::optional<gpr::TransferPrior> transfer_prior_from(
    const gpr::ModelSpec& spec,
    std::vector<std::pair<std::string, std::vector<gpr::Trial>>> sources,
    const GprModelSettings& s) {
  std::vector<gpr::GpModel> models;
  std::vector<gpr::TransferSource> named;
  gpr::FitOptions options;
  options.starts = s.fit_starts;
  for (auto& [name, trials] : sources) {
    if (trials.size() < std::max<std::size_t>(2, s.transfer_min_source_trials)) continue;
    if (trials.size() > s.transfer_max_source_trials) {
      trials.erase(trials.begin(),
                   trials.end() - static_cast<std::ptrdiff_t>(s.transfer_max_source_trials));
    }
    named.push_back({name, trials.size()});
    models.push_back(gpr::GpModel::fit(spec, std::move(trials), gpr::ModelChoices{}, options));
  }
  if (models.empty()) return std::nullopt;
  std::vector<const gpr::GpModel*> pointers;
  for (const auto& m : models) pointers.push_back(&m);
  return gpr::learn_transfer_prior(pointers, named);
}

Prediction GprScoopModel::predict(double score, double container_mg) const {
  const double x[] = {score, container_mg};
  return to_prediction(model_->predict(x));
}

double GprScoopModel::score_for(double desired_mg, double container_mg) const {
  gpr::InverseRequest r;
  r.target_mg = desired_mg;
  r.fixed = {{"container_mg", container_mg}};
  r.starts = settings_.inverse_starts;
  r.cross_check_slsqp = false;
  return gpr::solve_inverse(*model_, r).inputs.at(0);
}

void GprScoopModel::add(double score, double container_mg, double scooped_mg) {
  if (model_) model_->add_trial(gpr::Trial{{score, container_mg}, scooped_mg});
}

void GprScoopModel::refit(const store::TrialStore& store, const std::string& cell,
                          const std::string& material) {
  auto trials = trials_of(store, store::TrialKind::scoop, cell, material);
  std::optional<gpr::TransferPrior> prior;
  if (settings_.transfer && trials.size() >= std::max<std::size_t>(2, settings_.min_trials))
    prior = transfer_prior(store, store::TrialKind::scoop, "scoop", cell, material, settings_);
  model_ = fit("scoop", std::move(trials), settings_, std::move(prior));
}

Prediction GprPourModel::predict(const PourParams& p, double inscoop_mg) const {
  const double x[] = {p.angle_deg, p.accel_factor, inscoop_mg};
  return to_prediction(model_->predict(x));
}

PourParams GprPourModel::params_for(double desired_pour_mg, double inscoop_mg) const {
  gpr::InverseRequest r;
  r.target_mg = desired_pour_mg;
  r.fixed = {{"inscoop_mg", inscoop_mg}};
  r.starts = settings_.inverse_starts;
  r.cross_check_slsqp = false;
  const gpr::InverseResult result = gpr::solve_inverse(*model_, r);
  return PourParams{result.inputs.at(0), result.inputs.at(1)};
}

void GprPourModel::add(const PourParams& p, double inscoop_mg, double poured_mg) {
  if (model_) model_->add_trial(gpr::Trial{{p.angle_deg, p.accel_factor, inscoop_mg}, poured_mg});
}

void GprPourModel::refit(const store::TrialStore& store, const std::string& cell,
                         const std::string& material) {
  auto trials = trials_of(store, store::TrialKind::pour, cell, material);
  std::optional<gpr::TransferPrior> prior;
  if (settings_.transfer && trials.size() >= std::max<std::size_t>(2, settings_.min_trials))
    prior = transfer_prior(store, store::TrialKind::pour, "pour", cell, material, settings_);
  model_ = fit("pour", std::move(trials), settings_, std::move(prior));
}

void GprModelSet::refit(const store::TrialStore& store, const std::string& cell,
                        const std::string& material) {
  scoop_.refit(store, cell, material);
  pour_.refit(store, cell, material);
}

supervisor::TransferInfo GprModelSet::transfer_info() const {
  const auto& scoop = scoop_.model();
  const auto& pour = pour_.model();
  return transfer_info_of(scoop ? &*scoop : nullptr, pour ? &*pour : nullptr, settings_.transfer);
}

GprModelSettings recorded_settings(const store::TrialStore& store, const CellConfig& cell) {
  GprModelSettings settings;
  const auto choice = store.model_choice(cell.name, cell.material.name);
  settings.transfer = choice.has_value() && choice->transfer;
  return settings;
}

std::unique_ptr<ModelSet> make_gpr_models(const store::TrialStore& store, const CellConfig& cell) {
  return make_gpr_model_set(store, cell, recorded_settings(store, cell));
}

std::unique_ptr<GprModelSet> make_gpr_model_set(const store::TrialStore& store,
                                                const CellConfig& cell,
                                                const GprModelSettings& settings) {
  auto models = std::make_unique<GprModelSet>(settings);
  models->refit(store, cell.name, cell.material.name);
  return models;
}

namespace {
std::string summary_of(const gpr::GpModel* model, bool transfer_asked) {
  if (!model) return "";
  if (model->transfer()) return "transferred from " + model->transfer()->describe();
  return transfer_asked ? "not transferred (no other material on this cell with enough trials)"
                        : "";
}
}  // namespace

supervisor::TransferInfo transfer_info_of(const gpr::GpModel* scoop, const gpr::GpModel* pour,
                                          bool transfer_asked) {
  supervisor::TransferInfo info{summary_of(scoop, transfer_asked), summary_of(pour, transfer_asked),
                                ""};
  for (const gpr::GpModel* m : {scoop, pour})
    if (info.sources.empty() && m && m->transfer()) info.sources = m->transfer()->describe();
  return info;
}

std::string transfer_summary(const std::optional<gpr::GpModel>& model, bool transfer_asked) {
  return summary_of(model ? &*model : nullptr, transfer_asked);
}

}  // namespace granular::adapters
