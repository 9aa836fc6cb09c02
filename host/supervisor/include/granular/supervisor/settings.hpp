#pragma once
// The dispensing method's tuning: primitive parameters it chooses between and the priors of
// its expected-time model before the store holds measurements, and the thresholds its
// decisions compare against. Defaults documented inline; every name carries its unit
// (`_mg`, `_mm`, `_deg`, `_s`) or says what it is a fraction or a count of.
#include <array>
#include <chrono>

#include "granular/common/clock.hpp"

namespace granular::supervisor {

struct SupervisorSettings {
  // What the scoop holds, against the cell's tolerance (CellConfig::tolerance_mg).
  /// Under target - low_fraction_of_tolerance x tolerance the scoop holds too little: scoop
  /// again (at the first scoop, after an undershoot by a pour or a shake, never a success).
  double low_fraction_of_tolerance = 0.8;
  /// Under empty_scoop_fraction_of_tolerance x tolerance the scoop counts as empty (pile
  /// strokes may run, a scoop dives as into an empty scoop); above it, as holding material
  /// (a part-full scoop keeps its load, a stalled one is delivered as a portion).
  double empty_scoop_fraction_of_tolerance = 0.5;
  /// After the transfer the source's decrease must agree with the result within
  /// transfer_check_fraction_of_tolerance x tolerance, else the dispense fails.
  double transfer_check_fraction_of_tolerance = 0.5;
  /// Bulk pours after one scoop before only shakes follow (a count). At 2, a second pour that
  /// took less than predicted (26 mg of 34) left 10-15 mg to shake off at about 1.5 mg a
  /// shake: a third pour of 4 s is quicker than those ten shakes.
  int max_bulk_pours_per_scoop = 3;

  // Consolidation ("finger tapping"): vibrate with the scoop level before the adjustment.
  double consolidate_duty = 0.4;  ///< the board's thermal limit: average duty <= 0.5 over 1 s
  Nanoseconds consolidate_duration = std::chrono::milliseconds(1500);

  // Fine tuning: a shake tilts the scoop over the source to the tuner's tilt and holds it
  // while the motor vibrates. The tilt adapts to the material by scale feedback.
  double shake_duty = 0.45;
  Nanoseconds shake_hold = std::chrono::milliseconds(600);
  double shake_tilt_start_deg = 22.0;  ///< first tilt on a fresh store
  double shake_tilt_min_deg = 8.0;
  double shake_tilt_max_deg = 70.0;
  double shake_tilt_step_deg = 1.5;
  double shake_max_removal_mg = 3.0;  ///< the most one shake aims to remove
  /// Near the target a shake's hold shrinks so that it is expected to remove at most this
  /// fraction of the room above the re-scoop line (excess + low_fraction_of_tolerance x
  /// tolerance), judged by the last shake's removal per hold; never under
  /// shake_min_hold_fraction of shake_hold.
  double shake_room_fraction = 0.5;
  double shake_min_hold_fraction = 0.25;
  double shake_min_aim_mg = 0.05;  ///< the least one shake aims to remove
  /// A shake aims to remove this fraction of the excess (within the two bounds above).
  double shake_aim_fraction_of_excess = 0.5;
  /// The tuner's feedback, against the shake's aim: more than too_much_fraction_of_aim x
  /// aim fell, or more than the excess + too_much_fraction_of_tolerance x tolerance (the
  /// scoop went that far under the target): one step less tilt. Under
  /// nothing_fraction_of_aim x aim: one step more; under little_fraction_of_aim x aim:
  /// little_step_fraction of a step more.
  double shake_too_much_fraction_of_aim = 2.0;
  double shake_too_much_fraction_of_tolerance = 0.5;
  double shake_nothing_fraction_of_aim = 0.1;
  double shake_little_fraction_of_aim = 0.5;
  double shake_little_step_fraction = 0.5;
  /// The first tilt of a dispense: the least tilt among the store's latest
  /// shake_onset_samples shakes that made the material flow (removed at least
  /// shake_flow_min_removal_mg, at most shake_max_removal_mg) at a similar load (in-scoop
  /// within a factor shake_load_band_factor of this one's), less shake_onset_steps_back tilt
  /// steps. A fuller scoop flows at a lower tilt (on the simulated sand about 3 deg lower at
  /// 150 mg than at 40 mg), and starting from the latest shake of any load, two steps under
  /// it, cost two or three shakes that moved nothing in most doses of a queue.
  double shake_flow_min_removal_mg = 0.2;
  double shake_load_band_factor = 1.5;
  int shake_onset_samples = 5;
  double shake_onset_steps_back = 0.5;
  /// Without such shakes: the tilt of the store's latest shake that removed at least this
  /// (and at most shake_max_removal_mg), mg, ...
  double shake_remembered_min_removal_mg = 0.02;
  /// ... less this many tilt steps (it starts a little low and adapts up).
  double shake_remembered_steps_back = 2.0;
  /// Shaking stops once in-scoop <= target + stop_above_fraction * tolerance; the result
  /// counts as within tolerance from target - tolerance to target + tolerance.
  double stop_above_fraction = 0.5;

  // Bulk pour: the paper's thresholds, used while the store cannot yet predict times.
  double fallback_fine_tune_below_mg = 5.0;  ///< excess under this: shakes only
  double fallback_bulk_above_mg = 7.0;       ///< excess above this: bulk pour first
  double fallback_leave_mg = 5.0;            ///< a fallback pour aims to leave this excess
  /// Between the two: a fallback pour only if its predicted mean + this many sd stays
  /// within the excess + tolerance.
  double fallback_confident_sds = 2.0;

  // Bulk pour by expected time (once the store has measured pours and shakes).
  /// The pour's aims tried: the excess less the stop band less z standard deviations of
  /// the pour, for each z here; the one of least expected time wins (or shaking only).
  std::array<double, 7> pour_aim_short_sds = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0};
  double min_pour_aim_mg = 0.5;  ///< no pour is aimed at less than this, mg
  /// Times each aim is refined with the sd predicted at the previous aim (a count).
  int pour_aim_iterations = 2;
  /// An undershoot's cost: a scoop and the adjustment of this many pour residual sd plus
  /// undershoot_extra_mg.
  double undershoot_residual_sds = 2.0;
  double undershoot_extra_mg = 10.0;
  /// The rough adjustment estimate a scoop plan uses: a pour leaves at most this many pour
  /// residual sd plus the tolerance to shake off.
  double pour_leaves_residual_sds = 2.0;

  // Pile building: stop when the score does not improve by this much `pile_patience`
  // strokes in a row.
  double pile_min_improvement = 0.02;
  int pile_patience = 2;
  // Gathering strokes: the candidate strokes are perception's gathering sequence onto the
  // pile point (far side first, inward; PerceptionPort::assess_toward) instead of its greedy
  // strokes toward the wall point. The model strategies' stop rule: stroke until the scoop
  // model's prediction at the view after the latest stroke brings what is still needed
  // (pile_is_enough), without the patience rule; off: the score rule above for every
  // strategy. Both off by default: on the simulated cell the arm executes the fan's strokes
  // clamped (ends pulled to 16 mm from the centre, turned or shortened where a stroke does
  // not plan) and the scoop model's score input does not tell a pile from a film well, so on
  // thin:10 (100 training cycles) the sequence measured 88 s mean t_o with one request
  // failed, the sequence with the prediction stop 159 s, against 100 s for the greedy
  // strokes (docs/evaluation.md, "Thin sources").
  bool pile_gathering_strokes = false;
  bool pile_stop_by_prediction = false;
  // The baseline's fixed pile rule: in an edge case it builds the pile up to this score
  // (perception's 0-10 scale), or as far as strokes get it, then scoops. Chosen by the sweep
  // over training worlds in docs/results/baseline-sweep/ (the threshold with the least mean
  // t_o among those that landed every request).
  double baseline_pile_score = 6.0;
  // A pile stroke whose start and end lie within this of a stroke already made in this
  // dispense is passed over (it would scrape a band already scraped), mm. Perception
  // proposes the same stroke while its cluster stays: on thin sources the same stroke ran
  // again and again (score +0.01 each) while the scoops at its end took nothing.
  double stroke_band_mm = 4.0;
  // Repeated scoops: a path whose start and end lie within these of a path already scooped
  // in this dispense, by a scoop that gained under `scoop_band_min_gain_mg`, takes a band
  // already emptied; up to `scoop_band_tries` turned paths. A band that gave more (a pile,
  // and what slid off the blade at the lift, left at the path's end) is scooped again.
  double scoop_band_start_mm = 4.0;
  double scoop_band_end_mm = 8.0;
  double scoop_band_min_gain_mg = 1.0;
  // A thin source stalls: after the first scoop the strokes cannot run (they would pour the
  // scoop out) and later scoops take little. When the last `portion_window` scoops after
  // the first (since the pile was last built) gain on average so little that the scoops
  // left (limits.max_scoops) at that gain cannot make up what is missing, what the scoop
  // holds is emptied into the target as a portion (weighed: the source's loss after the
  // transfer) and strokes gather for the rest; at most `max_portions` portions a dispense.
  // (Emptying it back onto the source instead, the rule before, threw away what it had
  // gathered; under half the target it measured slower on the paper suite, 292.8 s
  // against 182.7 s for 60 mg from 1020 mg.)
  int portion_window = 3;
  // ... and only while at least this many scoops are left (limits.max_scoops) and more than
  // the tolerance is missing.
  int portion_min_scoops_left = 3;
  // A part-full scoop dives with ScoopDive::keep_load while more than this is missing, mg
  // (a top-up after an undershoot dives as usual: at the shallow pitch it took 15-40 mg
  // where 1 mg was missing, and the pour that followed undershot again).
  double keep_load_above_mg = 10.0;
  int max_portions = 3;
  // Paths ending at the dispense's fixed pile point shorter than this are dropped (strokes)
  // or started further inward (the scoop), mm.
  double pinned_min_path_mm = 10.0;
  // The scoop at a pile the strokes built (a thin source): its approach starts behind the
  // pile's foot, so the blade, lip at the floor, runs under the whole pile instead of diving
  // into its middle. The start moves back along the path (away from the pile point, staying
  // within the floor circle through the pile point) in steps of pile_approach_step_mm, up to
  // pile_approach_max_mm: the shortest approach whose band (the mass map's swept_mg) holds
  // all but pile_approach_slack_fraction of the most any candidate's does. 0 (the
  // default): perception's start as is. (At 12 mm the thin:10 suite measured mean t_s
  // 56.4 s against 63.6 s, but one of its ten, 199 mg from 1007 mg, gave up after 30 scoops;
  // so it is off until it measures better.)
  double pile_approach_max_mm = 0.0;
  // pile_dive: while the scoop is empty, a scoop at a pile the strokes built dives with
  // ScoopDive::pile (the robot's pile pitch: shallower, so the fuller scoop keeps its load)
  // instead of ScoopDive::capture. Off: on thin:50 (100 training cycles) its mean t_o over
  // the requests that landed fell (120.7 s -> 106.5-108.7 s at 10-20 deg) but one or two of
  // the 50 gave up after 30 scoops at every pitch tried, and as many took over 150 s.
  bool pile_dive = false;
  double pile_approach_step_mm = 2.0;
  double pile_approach_slack_fraction = 0.03;
  // Strokes end this far short of the pile point (along the stroke): the blade drops what it
  // pushed just ahead of where it stops, so a stroke ending at the point would leave the pile
  // beyond the scoop's reach (the scoop ends at the point too).
  double pile_stroke_short_mm = 4.0;
  int scoop_band_tries = 8;

  // The first scoop path of a dispense (and the first after a portion), for the model
  // strategies with a perception that sees: perception's path and the same path turned about
  // the container's centre in scoop_path_choices equal steps; the one whose predicted scoop
  // (the scoop model on the seen inputs along it) has the least expected time after it (the
  // re-scoops when it comes out short, the adjustment of what it brings) is scooped, and the
  // dispense's pile point is its end. Perception aims at the wall point nearest the main
  // centroid: a queue of doses from one source scooped there until it was a trench while the
  // material lay beside it. 1: perception's path only.
  int scoop_path_choices = 12;

  // Scoop plan (edge case): the aims tried are the view as it is and the target +
  // tolerance + each of these margins x the prediction's sd (at least scoop_margin_min_sd_mg).
  std::array<double, 9> scoop_aim_margin_sds = {0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0};
  double scoop_margin_min_sd_mg = 1.0;
  /// A plan counts a re-scoop as gaining at least this, mg, and at most this many re-scoops
  /// (a cell's limits.max_scoops is about this).
  double plan_min_rescoop_gain_mg = 1.0;
  double plan_max_rescoops = 30.0;

  // The expected-time model's learning.
  /// A prediction's sd is taken as at least this in a plan (a scoop's or a pour's), mg.
  double min_prediction_sd_mg = 0.05;
  /// Times and rates are learned from at most this many of the store's latest trials of
  /// each kind.
  int timing_window_trials = 200;
  /// Floors of the learned rates: score gain per stroke, and mg removed per shake.
  double min_score_gain_per_stroke = 0.01;
  double min_removed_per_shake_mg = 0.02;
  /// A re-scoop's gain is counted against its dispense's first scoop only if that took at
  /// least this, mg, and at most max_rescoop_fraction of it.
  double rescoop_min_first_scoop_mg = 1.0;
  double max_rescoop_fraction = 2.0;
  /// A pour's miss is taken relative to what it was predicted to pour, or to this if less,
  /// mg (a tiny pour's relative miss says nothing of a big one's).
  double pour_miss_min_predicted_mg = 5.0;
  /// ... and counted at most this large (relative): one pour of a scoop far fuller than the
  /// model had seen (predicted 123 mg, poured all 765 mg) set the planned spread of every
  /// later pour near 100 %, so they were not poured and the tuner shook for minutes.
  double pour_miss_max_relative = 1.0;
  /// Shakes the tuner takes beyond excess / removal rate as it closes in (a count).
  double fine_tune_extra_shakes = 1.0;

  // Priors of the expected-time model (replaced by the store's measurements as they come).
  double prior_stroke_s = 5.0;
  double prior_scoop_s = 8.0;
  double prior_pour_s = 5.0;
  double prior_shake_s = 3.0;
  double prior_removed_per_shake_mg = 0.3;
  double prior_score_gain_per_stroke = 0.3;
  double prior_pour_residual_sd_mg = 3.0;
  /// A bulk pour's miss relative to what it was predicted to pour (RMS), before any pour of
  /// a dispense measured it, and how many pours that prior weighs.
  double prior_pour_relative_sd = 0.04;
  double prior_pour_relative_weight = 4.0;
  /// What a scoop into a part-full scoop gains, as a fraction of the first scoop of its
  /// dispense, before the store measured it, and how many re-scoops that prior weighs.
  double prior_rescoop_fraction = 0.5;
  double prior_rescoop_weight = 4.0;

  // Training (`granular train`): random bulk-pour parameters are drawn from these bounds.
  double pour_angle_min_deg = 30.0;
  double pour_angle_max_deg = 80.0;
  double pour_accel_min = 0.2;
  double pour_accel_max = 1.0;
};

}  // namespace granular::supervisor
