#include "granular/adapters/seen_scoop_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "granular/common/errors.hpp"
#include "granular/gpr/mapped_inverse.hpp"

namespace granular::adapters {

namespace {

constexpr std::size_t kSeenInputs = 3;  // swept_mg, lip_height_mm, path_in_material_mm

std::vector<double> inputs_of(double score, double container_mg, const SeenInputs& s) {
  return {score, container_mg, s.swept_mg, s.lip_height_mm, s.path_in_material_mm};
}

Eigen::Vector3d as_vector(const SeenInputs& s) {
  return {s.swept_mg, s.lip_height_mm, s.path_in_material_mm};
}

/// The seen model's trials of a material: its scoops into an empty scoop that carry the
/// seen inputs (trials stored before they were recorded have none), with finite values.
std::vector<gpr::Trial> seen_trials_of(const store::TrialStore& store, const std::string& cell,
                                       const std::string& material) {
  std::vector<gpr::Trial> trials;
  for (const auto& t : store.trials(store::TrialKind::scoop, cell, material)) {
    if (!store::is_scoop_into_empty(t)) continue;
    const auto& scoop = t.get<store::ScoopTrial>();
    const ScoopView v = supervisor::scoop_view_of(scoop);
    if (!v.seen) continue;
    gpr::Trial g{inputs_of(v.score, v.container_mg, *v.seen), scoop.scooped_mg};
    bool finite = std::isfinite(g.outcome_mg);
    for (double x : g.inputs) finite = finite && std::isfinite(x);
    if (finite) trials.push_back(std::move(g));
  }
  return trials;
}

}  // namespace

std::string_view to_string(ScoopModelKind kind) {
  return kind == ScoopModelKind::paper ? "paper" : "seen";
}

ScoopModelKind scoop_model_kind_from_string(std::string_view name) {
  if (name == "paper") return ScoopModelKind::paper;
  if (name == "seen") return ScoopModelKind::seen;
  throw UsageError("--scoop-model: '" + std::string(name) + "' (expected paper or seen)");
}

gpr::ModelSpec seen_scoop_spec() {
  // The sigmoid mean on the band's mass: what a scoop can take is what lies under it, up to
  // the scoop's capacity.
  return gpr::ModelSpec{
      "scoop",
      {"score", "container_mg", "swept_mg", "lip_height_mm", "path_in_material_mm"},
      {true, false, false, false, false},
      "scooped_mg",
      2};
}

std::optional<SeenInputs> SeenScoopModel::seen_at(double score) const {
  if (!model_ || !view_ || !view_->seen) return std::nullopt;
  const Eigen::Vector3d v = as_vector(*view_->seen) + slope_per_score_ * (score - view_->score);
  // A mass, a height and a length are not negative.
  return SeenInputs{std::max(0.0, v[0]), std::max(0.0, v[1]), std::max(0.0, v[2])};
}

std::optional<std::vector<double>> SeenScoopModel::inputs_at(double score,
                                                             double container_mg) const {
  const std::optional<SeenInputs> s = seen_at(score);
  if (!s) return std::nullopt;
  return inputs_of(score, container_mg, *s);
}

Prediction SeenScoopModel::predict(double score, double container_mg) const {
  const auto x = inputs_at(score, container_mg);
  if (!x) return paper_.predict(score, container_mg);
  const gpr::Prediction p = model_->predict(*x);
  return {p.mean_mg, p.std_mg};
}

Prediction SeenScoopModel::predict_inputs(const ScoopView& in) const {
  if (!model_ || !in.seen) return paper_.predict(in.score, in.container_mg);
  const gpr::Prediction p = model_->predict(inputs_of(in.score, in.container_mg, *in.seen));
  return {p.mean_mg, p.std_mg};
}

double SeenScoopModel::score_for(double desired_mg, double container_mg) const {
  if (!inputs_at(0.0, container_mg)) return paper_.score_for(desired_mg, container_mg);
  const auto [lo, hi] = model_->input_range(0);
  gpr::MappedInverseRequest r;
  r.target_mg = desired_mg;
  r.bounds = {{lo, hi > lo ? hi : lo + 1.0}};
  r.starts = std::max(2, settings_.inverse_starts);
  r.inputs_of = [&](const std::vector<double>& u, std::vector<std::vector<double>>* jac) {
    const double score = u.at(0);
    std::vector<double> x = *inputs_at(score, container_mg);
    if (jac) {
      // d x / d score: 1 for the score, 0 for the source mass, the slopes for the seen
      // inputs (0 where clamped at zero).
      jac->assign(x.size(), std::vector<double>(1, 0.0));
      (*jac)[0][0] = 1.0;
      for (std::size_t i = 0; i < kSeenInputs; ++i)
        (*jac)[2 + i][0] = x[2 + i] > 0.0 ? slope_per_score_[static_cast<Eigen::Index>(i)] : 0.0;
    }
    return x;
  };
  return gpr::solve_inverse_mapped(*model_, r).decision.at(0);
}

void SeenScoopModel::add(double score, double container_mg, double scooped_mg) {
  paper_.add(score, container_mg, scooped_mg);
}

void SeenScoopModel::add_inputs(const ScoopView& in, double scooped_mg) {
  paper_.add(in.score, in.container_mg, scooped_mg);
  if (model_ && in.seen)
    model_->add_trial(gpr::Trial{inputs_of(in.score, in.container_mg, *in.seen), scooped_mg});
}

void SeenScoopModel::refit(const store::TrialStore& store, const std::string& cell,
                           const std::string& material) {
  paper_.refit(store, cell, material);
  model_.reset();
  slope_per_score_.setZero();
  std::vector<gpr::Trial> trials = seen_trials_of(store, cell, material);
  if (trials.size() < std::max<std::size_t>(2, settings_.min_trials)) return;
  // How the seen inputs move with the score: least squares on (1, score, container_mg).
  const auto n = static_cast<Eigen::Index>(trials.size());
  Eigen::MatrixXd a(n, 3);
  Eigen::MatrixXd b(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& x = trials[static_cast<std::size_t>(i)].inputs;
    a.row(i) << 1.0, x[0], x[1] / 1000.0;
    b.row(i) << x[2], x[3], x[4];
  }
  const Eigen::MatrixXd coef = a.colPivHouseholderQr().solve(b);
  slope_per_score_ = coef.row(1).transpose();
  if (!slope_per_score_.allFinite()) slope_per_score_.setZero();

  gpr::FitOptions options;
  options.starts = settings_.fit_starts;
  gpr::ModelChoices choices;
  if (settings_.transfer) {
    // The prior from the other materials' seen GPs, as the paper's model and the pour
    // model take theirs (`granular train --transfer`).
    std::vector<std::pair<std::string, std::vector<gpr::Trial>>> sources;
    for (const std::string& other : other_materials(store, store::TrialKind::scoop, cell, material))
      sources.emplace_back(other, seen_trials_of(store, cell, other));
    choices.transfer = transfer_prior_from(seen_scoop_spec(), std::move(sources), settings_);
  }
  gpr::GpModel model = gpr::GpModel::fit(seen_scoop_spec(), std::move(trials), choices, options);
  if (settings_.refit_every > 0) {
    gpr::FitOptions refit;
    refit.starts = 1;
    model.set_refit_schedule(settings_.refit_every, refit);
  }
  model_ = std::move(model);
}

void SeenGprModelSet::refit(const store::TrialStore& store, const std::string& cell,
                            const std::string& material) {
  scoop_.refit(store, cell, material);
  pour_.refit(store, cell, material);
}

supervisor::TransferInfo SeenGprModelSet::transfer_info() const {
  const auto& paper = scoop_.paper_model();
  const gpr::GpModel* scoop = scoop_.sees() ? &scoop_.seen_model() : (paper ? &*paper : nullptr);
  const auto& pour = pour_.model();
  return transfer_info_of(scoop, pour ? &*pour : nullptr, settings_.transfer);
}

std::function<std::unique_ptr<ModelSet>(const store::TrialStore&, const CellConfig&)>
make_models_for(ScoopModelKind kind) {
  if (kind == ScoopModelKind::paper) return make_gpr_models;
  return [](const store::TrialStore& store, const CellConfig& cell) -> std::unique_ptr<ModelSet> {
    auto models = std::make_unique<SeenGprModelSet>(recorded_settings(store, cell));
    models->refit(store, cell.name, cell.material.name);
    return models;
  };
}

}  // namespace granular::adapters
