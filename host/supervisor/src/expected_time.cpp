#include "granular/supervisor/expected_time.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace granular::supervisor {

namespace {

/// Quantiles of the standard normal at the midpoints of 16 equal-probability bins: the
/// expectation of f(X) is approximated by the mean of f at these points.
constexpr std::array<double, 16> kNormalNodes = {
    -1.8627, -1.3180, -1.0100, -0.7764, -0.5791, -0.4023, -0.2372, -0.0784,
    0.0784,  0.2372,  0.4023,  0.5791,  0.7764,  1.0100,  1.3180,  1.8627};

}  // namespace

double normal_cdf(double z) {
  return 0.5 * std::erfc(-z / std::sqrt(2.0));
}

TimingModel::TimingModel(const SupervisorSettings& s)
    : stroke_s(s.prior_stroke_s),
      scoop_s(s.prior_scoop_s),
      pour_s(s.prior_pour_s),
      shake_s(s.prior_shake_s),
      removed_per_shake_mg(s.prior_removed_per_shake_mg),
      score_gain_per_stroke(s.prior_score_gain_per_stroke),
      pour_residual_sd_mg(s.prior_pour_residual_sd_mg),
      pour_relative_sd(s.prior_pour_relative_sd),
      rescoop_fraction(s.prior_rescoop_fraction),
      settings_(s) {}

void TimingModel::learn(const std::vector<store::TrialRecord>& strokes,
                        const std::vector<store::TrialRecord>& scoops,
                        const std::vector<store::TrialRecord>& pours,
                        const std::vector<store::TrialRecord>& shakes) {
  const auto window = static_cast<std::size_t>(settings_.timing_window_trials);
  auto tail = [window](const std::vector<store::TrialRecord>& v) {
    return v.size() > window ? v.end() - static_cast<std::ptrdiff_t>(window) : v.begin();
  };
  for (auto* list : {&strokes, &scoops, &pours, &shakes})
    for (auto it = tail(*list); it != list->end(); ++it) observe(*it);
}

void TimingModel::observe(const store::TrialRecord& t) {
  switch (t.kind()) {
    case store::TrialKind::stroke: {
      stroke_sum_ += t.duration_s;
      stroke_s = stroke_sum_ / ++strokes_seen_;
      const auto& stroke = t.get<store::StrokeTrial>();
      const double gain = stroke.score_after - stroke.score_before;
      gain_sum_ += gain;
      score_gain_per_stroke =
          std::max(settings_.min_score_gain_per_stroke, gain_sum_ / ++gains_seen_);
      break;
    }
    case store::TrialKind::scoop: {
      scoop_sum_ += t.duration_s;
      scoop_s = scoop_sum_ / ++scoops_seen_;
      const double scooped = t.get<store::ScoopTrial>().scooped_mg;
      if (!t.dispense_id) break;
      if (store::is_scoop_into_empty(t)) {
        first_scoop_dispense_ = t.dispense_id;
        first_scoop_mg_ = scooped;
      } else if (first_scoop_dispense_ == t.dispense_id &&
                 first_scoop_mg_ >= settings_.rescoop_min_first_scoop_mg) {
        rescoop_fraction_sum_ +=
            std::clamp(scooped / first_scoop_mg_, 0.0, settings_.max_rescoop_fraction);
        ++rescoops_seen_;
        const double w = settings_.prior_rescoop_weight;
        rescoop_fraction =
            (w * settings_.prior_rescoop_fraction + rescoop_fraction_sum_) / (w + rescoops_seen_);
      }
      break;
    }
    case store::TrialKind::pour: {
      pour_sum_ += t.duration_s;
      pour_s = pour_sum_ / ++pours_seen_;
      const auto& pour = t.get<store::PourTrial>();
      if (pour.predicted_mg) {
        const double predicted_mg = *pour.predicted_mg;
        // At most pour_miss_max_relative: a pour the model got wildly wrong (a scoop far
        // fuller than any it had seen, poured out whole) says the model extrapolated, not
        // that every pour misses by that much; its own trial teaches the model that case.
        const double miss =
            std::clamp((pour.poured_mg - predicted_mg) /
                           std::max(settings_.pour_miss_min_predicted_mg, predicted_mg),
                       -settings_.pour_miss_max_relative, settings_.pour_miss_max_relative);
        pour_miss_square_sum_ += miss * miss;
        ++pour_misses_seen_;
        const double w = settings_.prior_pour_relative_weight;
        pour_relative_sd =
            std::sqrt((w * settings_.prior_pour_relative_sd * settings_.prior_pour_relative_sd +
                       pour_miss_square_sum_) /
                      (w + pour_misses_seen_));
      }
      break;
    }
    case store::TrialKind::shake:
      shake_sum_ += t.duration_s;
      removed_sum_ += std::max(0.0, t.get<store::ShakeTrial>().removed_mg);
      ++shakes_seen_;
      shake_s = shake_sum_ / shakes_seen_;
      removed_per_shake_mg =
          std::max(settings_.min_removed_per_shake_mg, removed_sum_ / shakes_seen_);
      break;
  }
}

double TimingModel::fine_tune_s(double excess_mg, double tolerance_mg) const {
  const double to_remove = excess_mg - settings_.stop_above_fraction * tolerance_mg;
  if (to_remove <= 0) return 0.0;
  // The tuner removes a little less per shake as it closes in: one extra shake on average.
  return shake_s * (to_remove / removed_per_shake_mg + settings_.fine_tune_extra_shakes);
}

double TimingModel::pile_s(double score_gain, int max_strokes) const {
  if (score_gain <= 0) return 0.0;
  const double strokes =
      std::min(static_cast<double>(max_strokes), std::ceil(score_gain / score_gain_per_stroke));
  return strokes * stroke_s;
}

double TimingModel::pour_sd_mg(const Prediction& predicted, double desired_mg) const {
  return std::max({predicted.sd_mg, pour_relative_sd * desired_mg, settings_.min_prediction_sd_mg});
}

double TimingModel::adjust_estimate_s(double excess_mg, double tolerance_mg) const {
  const double shakes_only = fine_tune_s(excess_mg, tolerance_mg);
  const double residual =
      std::min(excess_mg, settings_.pour_leaves_residual_sds * pour_residual_sd_mg + tolerance_mg);
  const double with_pour = pour_s + fine_tune_s(residual, tolerance_mg);
  return std::min(shakes_only, with_pour);
}

BulkPourDecision decide_bulk_pour(double excess_mg, double inscoop_mg, double tolerance_mg,
                                  const PourModel* pour_model, const TimingModel& timing,
                                  const SupervisorSettings& settings) {
  BulkPourDecision d;
  d.expected_shakes_only_s = timing.fine_tune_s(excess_mg, tolerance_mg);
  d.expected_s = d.expected_shakes_only_s;
  if (pour_model == nullptr || !pour_model->ready() || excess_mg <= tolerance_mg) return d;

  if (!timing.measured()) {
    // The paper's thresholds: shakes only under 5 mg, a bulk pour above 7 mg, and in between
    // a pour only if the model is confident enough not to undershoot.
    if (excess_mg < settings.fallback_fine_tune_below_mg) return d;
    const double desired =
        std::max(settings.min_pour_aim_mg, excess_mg - settings.fallback_leave_mg);
    const PourParams p = pour_model->params_for(desired, inscoop_mg);
    const Prediction pred = pour_model->predict(p, inscoop_mg);
    if (excess_mg <= settings.fallback_bulk_above_mg &&
        pred.mean_mg + settings.fallback_confident_sds * pred.sd_mg > excess_mg + tolerance_mg)
      return d;
    d.pour = true;
    d.params = p;
    d.predicted = pred;
    d.desired_pour_mg = desired;
    return d;
  }

  // Expected time of a pour aimed z standard deviations short of the excess. An undershoot
  // (poured > excess + tolerance) costs a re-scoop and a second adjustment.
  const double recovery_s =
      timing.scoop_s +
      timing.adjust_estimate_s(settings.undershoot_residual_sds * timing.pour_residual_sd_mg +
                                   settings.undershoot_extra_mg,
                               tolerance_mg);
  for (double z : settings.pour_aim_short_sds) {
    double desired =
        excess_mg - settings.stop_above_fraction * tolerance_mg - z * timing.pour_residual_sd_mg;
    PourParams p{};
    Prediction pred{};
    for (int iteration = 0; iteration < settings.pour_aim_iterations; ++iteration) {
      if (desired < settings.min_pour_aim_mg) break;
      p = pour_model->params_for(desired, inscoop_mg);
      pred = pour_model->predict(p, inscoop_mg);
      desired = excess_mg - settings.stop_above_fraction * tolerance_mg -
                z * timing.pour_sd_mg(pred, desired);
    }
    if (desired < settings.min_pour_aim_mg) continue;
    p = pour_model->params_for(desired, inscoop_mg);
    pred = pour_model->predict(p, inscoop_mg);
    const double sd = timing.pour_sd_mg(pred, desired);
    double expected = 0.0;
    for (double node : kNormalNodes) {
      const double poured = std::max(0.0, pred.mean_mg + node * sd);
      const double left = excess_mg - poured;
      expected += left < -tolerance_mg ? recovery_s : timing.fine_tune_s(left, tolerance_mg);
    }
    expected = timing.pour_s + expected / static_cast<double>(kNormalNodes.size());
    if (expected < d.expected_s) {
      d.pour = true;
      d.by_expected_time = true;
      d.params = p;
      d.predicted = pred;
      d.desired_pour_mg = desired;
      d.expected_s = expected;
    }
  }
  if (!d.pour) d.by_expected_time = true;
  return d;
}

double expected_after_scoop_s(const Prediction& pred, double target_mg, double tolerance_mg,
                              const TimingModel& timing) {
  const SupervisorSettings& settings = timing.settings();
  const double sd = std::max(pred.sd_mg, settings.min_prediction_sd_mg);
  double after = 0.0;
  for (double node : kNormalNodes) {
    const double scooped = std::max(0.0, pred.mean_mg + node * sd);
    if (scooped < target_mg - tolerance_mg) {
      // Scoop again (each time about the predicted mean) until the target is reached, then
      // adjust what the scoops hold together.
      const double gain =
          std::max(timing.rescoop_fraction * pred.mean_mg, settings.plan_min_rescoop_gain_mg);
      const double rescoops = std::min(settings.plan_max_rescoops,
                                       std::ceil((target_mg - tolerance_mg - scooped) / gain));
      after += rescoops * timing.scoop_s +
               timing.adjust_estimate_s(std::max(0.0, scooped + rescoops * gain - target_mg),
                                        tolerance_mg);
    } else {
      after += timing.adjust_estimate_s(scooped - target_mg, tolerance_mg);
    }
  }
  return after / static_cast<double>(kNormalNodes.size());
}

ScoopPlan plan_scoop(double target_mg, double container_mg, double current_score,
                     double tolerance_mg, bool allow_pile, int max_strokes,
                     const ScoopModel& scoop_model, const TimingModel& timing) {
  const SupervisorSettings& settings = timing.settings();
  ScoopPlan best;
  best.expected_s = std::numeric_limits<double>::infinity();
  const Prediction here = scoop_model.predict(current_score, container_mg);
  // The candidates: scooping the view as it is (a scoop that comes out short is followed by
  // another: often quicker than strokes when the view already holds a pile), then the
  // scores the inverse gives for aims a growing margin above the target.
  std::vector<double> margins_sd{-1.0};
  if (allow_pile)
    margins_sd.insert(margins_sd.end(), settings.scoop_aim_margin_sds.begin(),
                      settings.scoop_aim_margin_sds.end());
  for (double margin_sd : margins_sd) {
    const bool as_is = margin_sd < 0.0;
    const double desired =
        as_is ? here.mean_mg
              : target_mg + tolerance_mg +
                    margin_sd * std::max(here.sd_mg, settings.scoop_margin_min_sd_mg);
    const double score =
        as_is ? current_score
              : std::max(current_score, scoop_model.score_for(desired, container_mg));
    const Prediction pred = as_is ? here : scoop_model.predict(score, container_mg);
    double expected = timing.pile_s(score - current_score, max_strokes) + timing.scoop_s;
    expected += expected_after_scoop_s(pred, target_mg, tolerance_mg, timing);
    if (expected < best.expected_s) {
      best.desired_mg = desired;
      best.score_needed = score;
      best.predicted = pred;
      best.expected_s = expected;
    }
  }
  return best;
}

}  // namespace granular::supervisor
