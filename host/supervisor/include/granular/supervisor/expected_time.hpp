#pragma once
// The expected-time model of the method and the two decisions taken with it: how big a
// scoop to aim for (the pile score to build) and whether and how much to bulk-pour.
//
// Times and rates come from the store's trials of this cell and material (durations include
// the scale waits that measured them); until there are any, the settings' priors are used.
#include <cstdint>
#include <optional>
#include <vector>

#include "granular/store/records.hpp"
#include "granular/supervisor/ports.hpp"
#include "granular/supervisor/settings.hpp"

namespace granular::supervisor {

class TimingModel {
 public:
  explicit TimingModel(const SupervisorSettings& settings);
  /// Replaces the priors by the means of the given trials (a kind without trials keeps its
  /// prior). Uses at most the last `timing_window_trials` (200) trials of each kind.
  void learn(const std::vector<store::TrialRecord>& strokes,
             const std::vector<store::TrialRecord>& scoops,
             const std::vector<store::TrialRecord>& pours,
             const std::vector<store::TrialRecord>& shakes);
  /// Adds one trial to the running means.
  void observe(const store::TrialRecord& trial);

  /// Expected time to shake `excess_mg` down into the tolerance band.
  [[nodiscard]] double fine_tune_s(double excess_mg, double tolerance_mg) const;
  /// Expected time of the pile strokes that raise the score by `score_gain` (0 if <= 0).
  [[nodiscard]] double pile_s(double score_gain, int max_strokes) const;
  /// Rough expected adjustment time for `excess_mg` (shakes, or a pour then shakes,
  /// whichever is quicker), used when planning the scoop.
  [[nodiscard]] double adjust_estimate_s(double excess_mg, double tolerance_mg) const;

  double stroke_s, scoop_s, pour_s, shake_s;
  double removed_per_shake_mg;
  double score_gain_per_stroke;
  double pour_residual_sd_mg;
  /// RMS of (poured - predicted) / predicted over the dispenses' bulk pours (their trials
  /// carry `predicted_mg`), with the settings' prior: the pour model's own sd has come out
  /// about half the misses of big pours (5 mg on 95 mg), and a pour that takes too much
  /// costs a re-scoop.
  double pour_relative_sd;
  /// Mean gain of a re-scoop (a scoop into a part-full scoop) over the first scoop of its
  /// dispense, with the settings' prior: a plan that scoops the view as it is counts its
  /// re-scoops at this fraction of the predicted scoop.
  double rescoop_fraction;
  /// The spread to plan a pour of `desired_mg` with: the model's sd, or the misses measured
  /// relative to the pour, whichever is larger.
  [[nodiscard]] double pour_sd_mg(const Prediction& predicted, double desired_mg) const;
  /// True once the store has measured pours and shakes (the fallback thresholds apply until
  /// then).
  [[nodiscard]] bool measured() const { return pours_seen_ > 0 && shakes_seen_ > 0; }
  /// The settings it was made with (priors, floors, the scoop plan's candidates).
  [[nodiscard]] const SupervisorSettings& settings() const { return settings_; }

 private:
  int strokes_seen_ = 0, scoops_seen_ = 0, pours_seen_ = 0, shakes_seen_ = 0, gains_seen_ = 0;
  double stroke_sum_ = 0, scoop_sum_ = 0, pour_sum_ = 0, shake_sum_ = 0, removed_sum_ = 0,
         gain_sum_ = 0;
  int pour_misses_seen_ = 0;
  double pour_miss_square_sum_ = 0;
  int rescoops_seen_ = 0;
  double rescoop_fraction_sum_ = 0;
  std::optional<std::int64_t> first_scoop_dispense_;
  double first_scoop_mg_ = 0;
  SupervisorSettings settings_;
};

struct BulkPourDecision {
  bool pour = false;
  bool by_expected_time = false;  ///< false: the paper's thresholds decided (fallback)
  PourParams params;
  double desired_pour_mg = 0.0;
  Prediction predicted;
  double expected_s = 0.0;  ///< expected adjust time of the chosen option
  double expected_shakes_only_s = 0.0;
};

/// Decides whether to bulk-pour `excess_mg` (in-scoop minus target) out of `inscoop_mg`
/// before fine tuning. With a ready pour model and measured times it compares the expected
/// time of shaking only with that of pours aimed z standard deviations short of the excess
/// (z chosen to minimise expected time, counting an undershoot as a re-scoop); otherwise it
/// uses the paper's thresholds. `pour_model` may be null (no pour model: thresholds, and no
/// pour at all since nothing predicts it).
[[nodiscard]] BulkPourDecision decide_bulk_pour(double excess_mg, double inscoop_mg,
                                                double tolerance_mg, const PourModel* pour_model,
                                                const TimingModel& timing,
                                                const SupervisorSettings& settings);

struct ScoopPlan {
  double desired_mg = 0.0;    ///< what the scoop aims at
  double score_needed = 0.0;  ///< the distribution score to build the pile to
  Prediction predicted;       ///< the scoop model's prediction at that score
  double expected_s = 0.0;
};

/// Expected time after a scoop predicted at `pred` into an empty scoop, for `target_mg`: the
/// re-scoops when it comes out under the target (each about the predicted mean) and the
/// adjustment of what the scoops then hold. The scoop itself (timing.scoop_s) not included.
[[nodiscard]] double expected_after_scoop_s(const Prediction& pred, double target_mg,
                                            double tolerance_mg, const TimingModel& timing);

/// Chooses the scoop's aim: the target plus a margin minimising the expected time of pile
/// building, scooping (with a re-scoop when it comes out under), and adjustment.
/// `allow_pile` false (regular case) fixes the score at `current_score`.
/// Precondition: scoop_model.ready().
[[nodiscard]] ScoopPlan plan_scoop(double target_mg, double container_mg, double current_score,
                                   double tolerance_mg, bool allow_pile, int max_strokes,
                                   const ScoopModel& scoop_model, const TimingModel& timing);

/// Standard normal cumulative distribution.
[[nodiscard]] double normal_cdf(double z);

}  // namespace granular::supervisor
