#include "granular/supervisor/supervisor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"
#include "granular/supervisor/fine_tuner.hpp"
#include "granular/supervisor/phase_timer.hpp"
#include "granular/supervisor/scoop_geometry.hpp"

namespace granular::supervisor {

using store::TrialKind;

const char* to_string(DispenseCase c) {
  return c == DispenseCase::edge ? "edge" : "regular";
}

struct Supervisor::Run {
  Run(const Clock& clock, const DispenseRequest& r, double tol, const SupervisorSettings& s,
      double tilt)
      : request(r), tolerance_mg(tol), timer(clock), tuner(s, tilt, tol) {}
  DispenseRequest request;
  double tolerance_mg;  ///< the request's, else the cell's
  DispenseResult result;
  PhaseTimer timer;
  FineTuner tuner;
  double reference_mg = 0.0;  ///< settled source mass before the first scoop
  double delivered_mg = 0.0;  ///< portions emptied into the target so far (by the scale)
  double inscoop_mg = 0.0;    ///< the latest measurement of what the scoop holds
  double low_mg = 0.0;        ///< under this the scoop holds too little (re-scoop)
  double stop_mg = 0.0;       ///< at or under this fine tuning stops
  bool allow_pile = false;
  bool transferring = false;  ///< the final transfer has begun (the result is measured there)
  std::optional<SceneAssessment> scene;  ///< the latest view, if still current
  struct Band {
    ScoopPath path;
    double gain_mg =
        std::numeric_limits<double>::infinity();  ///< what it gained (inf until weighed)
  };
  std::vector<Band> scooped;          ///< the paths scooped so far (bands taken)
  std::vector<Stroke> stroked;        ///< the pile strokes made so far
  std::optional<PointMm> pile_point;  ///< where strokes gather and scoops end, once chosen
  ProgressSink progress;
  [[nodiscard]] bool uses_models() const { return supervisor::uses_models(request.strategy); }
  [[nodiscard]] bool bulk_pours() const { return supervisor::bulk_pours(request.strategy); }
  [[nodiscard]] bool reads_truth() const { return supervisor::reads_truth(request.strategy); }
  /// The re-scoop decision: the scoop holds too little (under low_mg), scoop (again).
  [[nodiscard]] bool holds_too_little() const { return inscoop_mg < low_mg; }
  /// What the scoop must still bring: the target less the portions delivered.
  [[nodiscard]] double owed_mg() const { return request.target_mg - delivered_mg; }
  /// Strokes built a pile in this dispense (the scoops end at it).
  [[nodiscard]] bool pile_built() const { return result.pile_strokes > 0; }
  void say(const std::string& line) const {
    if (progress) progress(line);
  }
};

Supervisor::Supervisor(Clock& clock, CellConfig cell, CellPorts ports, store::TrialStore& store,
                       SupervisorSettings settings)
    : clock_(clock),
      cell_(std::move(cell)),
      ports_(ports),
      store_(store),
      settings_(settings),
      timing_(settings) {
  if (!ports_.scale || !ports_.robot || !ports_.perception)
    throw std::invalid_argument("Supervisor: scale, robot and perception ports are required");
  const auto& name = cell_.name;
  const auto& material = cell_.material.name;
  timing_.learn(store_.trials(TrialKind::stroke, name, material),
                store_.trials(TrialKind::scoop, name, material),
                store_.trials(TrialKind::pour, name, material),
                store_.trials(TrialKind::shake, name, material));
}

bool last_dispense_aborted(const store::TrialStore& store, const std::string& cell) {
  const auto all = store.dispenses();
  for (auto it = all.rbegin(); it != all.rend(); ++it)
    if (it->cell == cell) return it->state == store::DispenseState::aborted;
  return false;
}

bool needs_recovery(const store::TrialStore& store, const std::string& cell) {
  return !store.unfinished_dispenses().empty() || last_dispense_aborted(store, cell);
}

bool Supervisor::needs_recovery() const {
  return supervisor::needs_recovery(store_, cell_.name);
}

int Supervisor::recover_unfinished() {
  const auto unfinished = store_.unfinished_dispenses();
  if (unfinished.empty()) {
    // A dispense stopped on request left the scoop as it was: empty it before the next one
    // (its record stays `aborted`).
    if (!last_dispense_aborted(store_, cell_.name)) return 0;
    ports_.scale->stop_vibration();
    ports_.robot->empty_into_source();
    ports_.robot->go_home();
    (void)ports_.scale->settled_mass_mg();
    return 1;
  }
  ports_.scale->stop_vibration();
  ports_.robot->empty_into_source();
  ports_.robot->go_home();
  // Re-tare: the dispensing reference is re-established from a settled reading; the board's
  // zero (taken with the empty container) is kept so that the source mass stays known.
  const double source_mg = ports_.scale->settled_mass_mg();
  for (const auto& d : unfinished)
    store_.mark_recovered(d.id, fmt::format("recovered after a crash: scoop emptied into the "
                                            "source, source re-weighed at {:.1f} mg",
                                            source_mg));
  return static_cast<int>(unfinished.size());
}

double Supervisor::check_request(const DispenseRequest& request) {
  const auto& limits = cell_.limits;
  if (!std::isfinite(request.target_mg) || request.target_mg < limits.min_target_mg ||
      request.target_mg > limits.max_target_mg)
    throw UsageError(fmt::format("target {} mg is outside {}-{} mg", request.target_mg,
                                 limits.min_target_mg, limits.max_target_mg));
  (void)resolve_tolerance_mg(request.tolerance_mg, cell_, "tolerance");
  if (reads_truth(request.strategy) && ports_.truth == nullptr)
    throw UsageError("the oracle strategy needs the simulated cell (it reads the world's truth)");
  if (uses_models(request.strategy) &&
      (!ports_.scoop_model || !ports_.pour_model || !ports_.scoop_model->ready() ||
       !ports_.pour_model->ready()))
    throw UsageError(
        "the models are not trained for this cell and material: run "
        "`granular train` first");
  const double source_mg = ports_.scale->settled_mass_mg();
  if (request.target_mg > source_mg - limits.reserve_mg)
    throw UsageError(
        fmt::format("target {} mg is more than the source holds minus the reserve "
                    "({:.1f} mg - {} mg)",
                    request.target_mg, source_mg, limits.reserve_mg));
  return source_mg;
}

SceneAssessment Supervisor::assess(Run& run, double container_mg) {
  // Perception aims its strokes and the scoop at the wall point nearest the material's main
  // centroid. A stroke moves that centroid (the band it cleared), and the next view would
  // gather toward another wall point, dragging the pile just built away: so the first view
  // of a dispense fixes the point, and later strokes and scoops end there.
  // With pile_gathering_strokes the candidate strokes are perception's gathering sequence
  // onto the pile point, in the order they are to run (the first view: onto its own wall
  // point, which becomes the pile point).
  SceneAssessment s = settings_.pile_gathering_strokes
                          ? ports_.perception->assess_toward(container_mg, run.pile_point)
                          : ports_.perception->assess(container_mg);
  if (!run.pile_point) {
    choose_scoop_path(run, s, container_mg);
    run.pile_point = s.scoop_path.end;
  }
  const PointMm pile_point = *run.pile_point;
  for (Stroke& st : s.strokes)
    st = stroke_toward(st.from, pile_point, settings_.pile_stroke_short_mm);
  s.strokes.erase(std::remove_if(s.strokes.begin(), s.strokes.end(),
                                 [&](const Stroke& st) {
                                   return distance_mm(st.to, st.from) <
                                          settings_.pinned_min_path_mm;
                                 }),
                  s.strokes.end());
  s.scoop_path = scoop_path_to(s.scoop_path, pile_point, settings_.pinned_min_path_mm);
  // What the mass map shows under the path the scoop will take: the seen model's inputs,
  // and the view its plans (a score still to be built) start from. At a pile the strokes
  // built, the path first gets a pile's approach.
  s.seen = ports_.perception->seen_along(s.scoop_path);
  if (s.seen && run.pile_built() && settings_.pile_approach_max_mm > 0.0) approach_pile(s);
  if (ports_.scoop_model) ports_.scoop_model->set_view({s.score, container_mg, s.seen});
  return s;
}

void Supervisor::approach_pile(SceneAssessment& s) {
  auto swept_of = [&](const ScoopPath& p) -> std::optional<double> {
    const std::optional<SeenInputs> seen = ports_.perception->seen_along(p);
    return seen ? std::optional(seen->swept_mg) : std::nullopt;
  };
  s.scoop_path =
      pile_approach(s.scoop_path, swept_of, settings_.pile_approach_max_mm,
                    settings_.pile_approach_step_mm, settings_.pile_approach_slack_fraction);
  s.seen = ports_.perception->seen_along(s.scoop_path);
}

void Supervisor::choose_scoop_path(const Run& run, SceneAssessment& s, double container_mg) const {
  const int n = settings_.scoop_path_choices;
  if (n < 2 || !run.uses_models() || !ports_.scoop_model || !ports_.scoop_model->ready() ||
      !scoop_counts_empty(run))
    return;
  const double owed_mg = run.owed_mg();
  int best = 0;
  double best_s = std::numeric_limits<double>::infinity();
  Prediction best_prediction;
  for (int k = 0; k < n; ++k) {
    const ScoopPath p = rotated_about_centre(s.scoop_path, 360.0 * k / n);
    const std::optional<SeenInputs> seen = ports_.perception->seen_along(p);
    if (!seen) return;  // no mass map: perception's path
    Prediction predicted = ports_.scoop_model->predict_inputs({s.score, container_mg, seen});
    // No scoop takes more than lies under its blade, whatever a model far from its trials
    // predicts.
    predicted.mean_mg = std::min(predicted.mean_mg, seen->swept_mg);
    const double expected_s = expected_after_scoop_s(predicted, owed_mg, run.tolerance_mg, timing_);
    if (expected_s < best_s) {
      best = k;
      best_s = expected_s;
      best_prediction = predicted;
    }
  }
  if (best == 0) return;
  s.scoop_path = rotated_about_centre(s.scoop_path, 360.0 * best / n);
  run.say(fmt::format("scoop path turned by {:.0f} deg: predicted {:.1f} +/- {:.1f} mg there",
                      360.0 * best / n, best_prediction.mean_mg, best_prediction.sd_mg));
}

void Supervisor::pass_over_strokes_made(Run& run) const {
  auto made = [&](const Stroke& st) {
    return std::any_of(run.stroked.begin(), run.stroked.end(),
                       [&](const Stroke& q) { return same_band(st, q, settings_.stroke_band_mm); });
  };
  auto& candidates = run.scene->strokes;
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(), made), candidates.end());
}

double Supervisor::measure_source_mg(const Run& run) {
  if (run.reads_truth()) return ports_.truth->in_source_mg();
  return ports_.scale->settled_mass_mg();
}

double Supervisor::measure_inscoop_mg(const Run& run) {
  if (run.reads_truth()) return ports_.truth->in_scoop_mg();
  return run.reference_mg - run.delivered_mg - ports_.scale->settled_mass_mg();
}

void Supervisor::record(Run& run, double started_s, const store::TrialData& data) {
  store::TrialRecord t{{.dispense_id = run.result.dispense_id,
                        .cell = cell_.name,
                        .material = cell_.material.name,
                        .started_s = started_s,
                        .duration_s = clock_.now_s() - started_s},
                       data};
  t.id = store_.add_trial(t);
  timing_.observe(t);
  // Online update: the models take each scoop and pour as it happens, so the next plan of
  // this same dispense already knows it (a pour that moved far more than predicted is not
  // repeated on the same belief).
  if (const auto* scoop = t.get_if<store::ScoopTrial>();
      scoop && ports_.scoop_model && store::is_scoop_into_empty(t))
    ports_.scoop_model->add_inputs(scoop_view_of(*scoop), scoop->scooped_mg);
  if (const auto* pour = t.get_if<store::PourTrial>(); pour && ports_.pour_model)
    ports_.pour_model->add(PourParams{pour->angle_deg, pour->accel_factor}, pour->inscoop_mg,
                           pour->poured_mg);
}

DispenseResult Supervisor::dispense(const DispenseRequest& request, const ProgressSink& progress) {
  // Range checks first (nothing moves), then the recovery of a crashed dispense, then the
  // source check on a settled reading.
  const auto& limits = cell_.limits;
  const double tol = resolve_tolerance_mg(request.tolerance_mg, cell_, "tolerance");
  if (!std::isfinite(request.target_mg) || request.target_mg < limits.min_target_mg ||
      request.target_mg > limits.max_target_mg)
    (void)check_request(request);  // throws the range error
  if (const int recovered = recover_unfinished(); recovered > 0 && progress)
    progress(fmt::format("recovered {} unfinished dispense(s)", recovered));
  const double source_mg = check_request(request);

  Run run(clock_, request, tol, settings_, settings_.shake_tilt_start_deg);
  run.progress = progress;
  run.reference_mg = source_mg;
  run.low_mg = request.target_mg - settings_.low_fraction_of_tolerance * tol;
  run.stop_mg = request.target_mg + settings_.stop_above_fraction * tol;
  DispenseResult& r = run.result;
  r.target_mg = request.target_mg;
  r.tolerance_mg = tol;
  r.source_mg = source_mg;
  r.strategy = request.strategy;

  r.dispense_id = store_.begin_dispense(
      to_dispense_record(r, cell_.name, cell_.material.name, store::DispenseState::running));

  auto finish = [&](store::DispenseState state) {
    run.timer.stop();
    r.t_p_s = run.timer.seconds(Phase::pile);
    r.t_s_s = run.timer.seconds(Phase::scoop);
    r.t_d_s = run.timer.seconds(Phase::adjust);
    r.t_t_s = run.timer.seconds(Phase::transfer);
    r.t_o_s = r.t_p_s + r.t_s_s + r.t_d_s;
    store_.finish_dispense(to_dispense_record(r, cell_.name, cell_.material.name, state));
  };

  try {
    run.timer.enter(Phase::scoop);
    ports_.robot->go_home();
    run.scene = assess(run, source_mg);
    bool edge = source_mg < limits.edge_case_below_mg;
    if (!edge && ports_.scoop_model && ports_.scoop_model->ready()) {
      const Prediction here = ports_.scoop_model->predict(run.scene->score, source_mg);
      edge = here.mean_mg < request.target_mg + tol;  // too spread to scoop it
    }
    r.dispense_case = edge ? DispenseCase::edge : DispenseCase::regular;
    run.allow_pile = edge;
    run.say(fmt::format("{} case: {:.1f} mg in the source, score {:.2f}; target {} +/- {} mg ({})",
                        to_string(r.dispense_case), source_mg, run.scene->score, request.target_mg,
                        tol, to_string(request.strategy)));

    pile_and_scoop(run, run.allow_pile);
    consolidate(run);
    adjust(run);
    transfer(run);
    finish(r.within_tolerance ? store::DispenseState::succeeded : store::DispenseState::failed);
  } catch (const Aborted& e) {
    // Stopped on request: the motor off by a board command first (the arm already holds
    // where it is: the robot adapter answers the controller with its feedback), then the
    // record of what reached the target. Nothing else moves; the next dispense's recovery
    // empties the scoop into the source.
    std::string motor = "the vibration motor was stopped by a board command";
    try {
      ports_.scale->stop_vibration();
    } catch (const std::exception& stop) {
      motor = std::string(
                  "the vibration motor did not confirm the stop (the board's "
                  "heartbeat failsafe stops it): ") +
              stop.what();
    }
    if (!run.transferring) {
      r.dispensed_mg = run.delivered_mg;
      r.error_mg = r.dispensed_mg - request.target_mg;
      r.message = fmt::format("{}; {:.2f} mg delivered to the target in {} portion(s); {}",
                              e.what(), run.delivered_mg, r.portions, motor);
    } else {
      r.message = fmt::format(
          "{} during the transfer: up to {:.2f} mg (the scoop's contents) may have reached the "
          "target; {}",
          e.what(), r.dispensed_mg, motor);
    }
    r.within_tolerance = false;
    finish(store::DispenseState::aborted);
    throw;
  } catch (const std::exception& e) {
    r.message = e.what();
    try {
      ports_.scale->stop_vibration();
    } catch (const std::exception& stop) {  // the fault above is what is reported
      run.say(std::string("after the fault, the vibration motor did not stop: ") + stop.what());
    }
    // A fault before the final transfer: the target holds the portions delivered (weighed
    // as the source's loss at each), not nothing; what the scoop still holds is not in it.
    if (!run.transferring) {
      r.dispensed_mg = run.delivered_mg;
      r.error_mg = r.dispensed_mg - request.target_mg;
    }
    finish(store::DispenseState::failed);
    throw;
  }

  return r;
}

void Supervisor::pile_and_scoop(Run& run, bool allow_pile) {
  while (run.holds_too_little()) {
    give_up_without_scoops_left(run);
    run.timer.enter(Phase::scoop);
    const double container_mg =
        run.result.scoops == 0 ? run.result.source_mg : measure_source_mg(run);
    if (!run.scene) run.scene = assess(run, container_mg);
    const double score_needed = score_to_build(run, container_mg, allow_pile);
    // A pile stroke tilts the scoop to its scraping pitch, which would pour back whatever
    // an earlier scoop holds: pile only with an empty scoop, later scoops go straight in.
    if (allow_pile && scoop_counts_empty(run)) build_pile(run, container_mg, score_needed);
    scoop_once(run, container_mg);
    if (allow_pile) {
      if (const std::optional<Stall> stall = stalled(run)) deliver_portion(run, *stall);
    }
  }
}

void Supervisor::give_up_without_scoops_left(const Run& run) const {
  const DispenseResult& r = run.result;
  if (r.scoops >= cell_.limits.max_scoops)
    throw CellFault(
        fmt::format("gave up after {} scoops with {:.1f} mg in the scoop and {:.1f} mg "
                    "delivered in {} portion(s) (target {} mg)",
                    r.scoops, run.inscoop_mg, run.delivered_mg, r.portions, run.request.target_mg));
}

bool Supervisor::scoop_counts_empty(const Run& run) const {
  return run.inscoop_mg < settings_.empty_scoop_fraction_of_tolerance * run.tolerance_mg;
}

bool Supervisor::scoop_holds_material(const Run& run) const {
  return run.inscoop_mg > settings_.empty_scoop_fraction_of_tolerance * run.tolerance_mg;
}

double Supervisor::score_to_build(Run& run, double container_mg, bool allow_pile) {
  const DispenseResult& r = run.result;
  const double tol = run.tolerance_mg;
  const double needed_mg = run.owed_mg() - run.inscoop_mg;

  // How gathered must the material be? gpr, gpr-no-pour, oracle: the score the scoop model's
  // inverse gives for the expected-time margin; baseline: its fixed threshold;
  // baseline-saturate: as gathered as strokes make it.
  double score_needed = run.scene->score;
  if (allow_pile) {
    if (run.uses_models()) {
      const ScoopPlan plan =
          plan_scoop(needed_mg, container_mg, run.scene->score, tol, true,
                     cell_.limits.max_pile_strokes, *ports_.scoop_model, timing_);
      score_needed = plan.score_needed;
      run.say(
          fmt::format("scoop plan: aim {:.1f} mg, score {:.2f} -> {:.2f} (predicted "
                      "{:.1f} +/- {:.1f} mg, expected {:.0f} s)",
                      plan.desired_mg, run.scene->score, plan.score_needed, plan.predicted.mean_mg,
                      plan.predicted.sd_mg, plan.expected_s));
    } else if (run.request.strategy == Strategy::baseline) {
      score_needed = settings_.baseline_pile_score;
    } else {
      score_needed = std::numeric_limits<double>::infinity();
    }
    // After a stall the model's score was not enough here: gather as far as strokes can.
    // The same when the latest scoops into the empty scoop brought next to nothing (each
    // under scoop_band_min_gain_mg): the view's score has not been enough here either.
    if (r.portions > 0 || scoops_brought_nothing(run))
      score_needed = std::numeric_limits<double>::infinity();
  }
  return score_needed;
}

bool Supervisor::scoops_brought_nothing(const Run& run) const {
  const auto window = static_cast<std::size_t>(std::max(1, settings_.portion_window));
  if (!scoop_counts_empty(run) || run.scooped.size() < window) return false;
  return std::all_of(
      run.scooped.end() - static_cast<std::ptrdiff_t>(window), run.scooped.end(),
      [&](const Run::Band& band) { return band.gain_mg < settings_.scoop_band_min_gain_mg; });
}

bool pile_is_enough(const Prediction& at_pile, double needed_mg) {
  return at_pile.mean_mg >= needed_mg;
}

void Supervisor::build_pile(Run& run, double container_mg, double score_needed) {
  int strokes = 0, without_gain = 0;
  // gpr, gpr-no-pour, oracle: stroke until the scoop the model predicts at the pile (the
  // view after the latest stroke) brings what the request still needs; a stroke that does
  // not raise the score does not end the pile (a thin layer's score moves little while the
  // first strokes gather), the sequence of strokes running out does. The baselines: their
  // score rules, and stop when the score stops improving.
  const bool by_prediction =
      settings_.pile_stop_by_prediction && run.uses_models() && run.result.portions == 0;
  const double needed_mg = run.owed_mg() - run.inscoop_mg;
  auto enough = [&] {
    if (by_prediction)
      return pile_is_enough(ports_.scoop_model->predict(run.scene->score, container_mg),
                            needed_mg + run.tolerance_mg);
    return run.scene->score >= score_needed;
  };
  while (!enough() && strokes < cell_.limits.max_pile_strokes &&
         (by_prediction || without_gain < settings_.pile_patience) && !run.scene->strokes.empty()) {
    run.timer.enter(Phase::pile);
    // A stroke along one already made in this dispense scrapes a band already scraped:
    // perception proposes the same stroke while its cluster stays, so those are passed
    // over for the other candidates; with none left the pile is as built as it gets.
    pass_over_strokes_made(run);
    if (run.scene->strokes.empty()) break;
    const std::optional<double> score_gain = stroke_once(run, container_mg);
    if (!score_gain) {
      ++without_gain;
      continue;
    }
    ++strokes;
    without_gain = *score_gain < settings_.pile_min_improvement ? without_gain + 1 : 0;
  }
}

std::optional<double> Supervisor::stroke_once(Run& run, double container_mg) {
  DispenseResult& r = run.result;
  const double started = clock_.now_s();
  const double before = run.scene->score;
  if (const Refusal refused = ports_.robot->try_stroke(run.scene->strokes.front())) {
    // This stroke cannot be reached: try the next candidate; nothing moved.
    run.say("pile stroke skipped: " + *refused);
    run.scene->strokes.erase(run.scene->strokes.begin());
    return std::nullopt;
  }
  run.stroked.push_back(run.scene->strokes.front());
  run.scene = assess(run, container_mg);
  record(
      run, started,
      store::StrokeTrial{
          .score_before = before, .container_mg = container_mg, .score_after = run.scene->score});
  ++r.pile_strokes;
  run.say(fmt::format("pile stroke {}: score {:.2f} -> {:.2f}", r.pile_strokes, before,
                      run.scene->score));
  return run.scene->score - before;
}

void Supervisor::scoop_once(Run& run, double container_mg) {
  DispenseResult& r = run.result;
  run.timer.enter(Phase::scoop);
  const double started = clock_.now_s();
  const double before_mg = run.inscoop_mg;
  scoop_fresh_band(run);
  // The seen inputs of the path scooped (a fresh band's turned path is not perception's),
  // on the view it was planned on.
  const std::optional<SeenInputs> seen =
      run.scooped.empty() ? run.scene->seen
                          : ports_.perception->seen_along(run.scooped.back().path);
  run.inscoop_mg = measure_inscoop_mg(run);
  if (!run.scooped.empty()) run.scooped.back().gain_mg = run.inscoop_mg - before_mg;
  ++r.scoops;
  record(run, started,
         with_seen(store::ScoopTrial{.score = run.scene->score,
                                     .container_mg = container_mg,
                                     .inscoop_before_mg = before_mg,
                                     .scooped_mg = run.inscoop_mg - before_mg},
                   seen));
  run.scene.reset();  // the scoop changed the material
  run.say(fmt::format("scoop {}: {:.2f} mg in the scoop", r.scoops, run.inscoop_mg));
}

std::optional<Supervisor::Stall> Supervisor::stalled(const Run& run) const {
  const DispenseResult& r = run.result;
  const double tol = run.tolerance_mg;
  const double missing_mg = run.owed_mg() - run.inscoop_mg;
  // Stalled: at the recent re-scoops' average gain since the pile was built, the scoops
  // left cannot make up what is missing. The average of a few, not the last gain: a thin
  // layer's gains scatter (2-15 mg) and one poor dive proves nothing.
  const int scoops_left = cell_.limits.max_scoops - r.scoops;
  const int window =
      std::min<int>(settings_.portion_window, static_cast<int>(run.scooped.size()) - 1);
  double recent_gain_mg = 0.0;
  for (int i = 0; i < window; ++i)
    recent_gain_mg += run.scooped[run.scooped.size() - 1 - static_cast<std::size_t>(i)].gain_mg;
  if (window > 0) recent_gain_mg /= window;
  if (window == settings_.portion_window && scoop_holds_material(run) && missing_mg > tol &&
      scoops_left >= settings_.portion_min_scoops_left &&
      recent_gain_mg * scoops_left < missing_mg && r.portions < settings_.max_portions)
    return Stall{recent_gain_mg, missing_mg};
  return std::nullopt;
}

void Supervisor::deliver_portion(Run& run, const Stall& stall) {
  DispenseResult& r = run.result;
  // Strokes need an empty scoop: deliver what it holds as a portion, then gather again
  // for the rest. The portion is what the source lost so far, weighed after the
  // transfer (what fell back into the source on the way is not counted). Its motion
  // counts as scooping time: t_o is not to look shorter for it.
  ports_.robot->transfer_to_target();
  const double portion_mg = run.reference_mg - run.delivered_mg - ports_.scale->settled_mass_mg();
  run.delivered_mg += portion_mg;
  run.low_mg -= portion_mg;
  run.stop_mg -= portion_mg;
  ++r.portions;
  run.inscoop_mg = measure_inscoop_mg(run);
  run.scooped.clear();
  // The scoops took the material near the pile point: the next view gathers toward the
  // wall point nearest where the rest now lies.
  run.pile_point.reset();
  run.say(
      fmt::format("scoops stalled ({:.1f} mg a re-scoop, {:.1f} mg missing): emptied {:.2f} mg "
                  "into the target as portion {}, {:.2f} mg still owed",
                  stall.recent_gain_mg, stall.missing_mg, portion_mg, r.portions, run.owed_mg()));
}

void Supervisor::scoop_fresh_band(Run& run) {
  // Perception aims at the main centroid. When the material is spread evenly that stays
  // where it was, and scooping the same band again takes only what slid back in (an
  // earlier scoop there gained little): then the path is turned about the container's centre
  // (golden-angle steps, so the bands spread around the floor) to material no scoop has taken yet.
  // Turned paths the arm cannot plan are passed over. Then perception's own path; if the arm cannot
  // plan that one (the scoop's body would touch the wall: a path that meets the wall at a slant),
  // the same length straight in towards its end (radial, the body clear of the wall), then the
  // turned paths not tried yet. The last refusal is the dispense's.
  const ScoopPath& seen = run.scene->scoop_path;
  auto taken = [&](const ScoopPath& p) {
    for (const Run::Band& band : run.scooped) {
      if (same_band(p, band.path, settings_.scoop_band_start_mm, settings_.scoop_band_end_mm) &&
          band.gain_mg < settings_.scoop_band_min_gain_mg)
        return true;
    }
    return false;
  };
  // A part-full scoop gathering toward a target still far off dives shallower, so that it
  // keeps its load; a top-up (an undershoot by a few mg) dives as usual: it wants a little.
  const bool part_full = scoop_holds_material(run);
  // With pile_dive, an empty scoop at a pile the strokes built dives as for a pile.
  ScoopDive dive = ScoopDive::capture;
  if (part_full && run.owed_mg() - run.inscoop_mg > settings_.keep_load_above_mg)
    dive = ScoopDive::keep_load;
  else if (!part_full && settings_.pile_dive && run.pile_built())
    dive = ScoopDive::pile;
  auto attempt = [&](const ScoopPath& p) {
    if (const Refusal refused = ports_.robot->try_scoop(p, dive)) {
      run.say("scoop path passed over: " + *refused);
      return false;
    }
    run.scooped.push_back({p});
    return true;
  };
  const bool seen_taken = taken(seen);
  if (seen_taken) {
    for (int k = 1; k <= settings_.scoop_band_tries; ++k) {
      const ScoopPath p = golden_turn(seen, k);
      if (taken(p)) continue;
      if (attempt(p)) {
        run.say(fmt::format("scooped a fresh band: path turned by {:.0f} deg",
                            std::fmod(golden_turn_deg(k), 360.0)));
        return;
      }
    }
  }
  if (attempt(seen)) return;
  std::vector<ScoopPath> fallbacks;
  if (!at_centre(seen.end)) fallbacks.push_back(radial_path(seen, settings_.pinned_min_path_mm));
  if (!seen_taken)
    for (int k = 1; k <= settings_.scoop_band_tries; ++k) fallbacks.push_back(golden_turn(seen, k));
  for (std::size_t i = 0; i + 1 < fallbacks.size(); ++i)
    if (attempt(fallbacks[i])) return;
  const ScoopPath last = fallbacks.empty() ? seen : fallbacks.back();
  ports_.robot->scoop(last, dive);  // throws PlanningRefused if this one cannot be planned either
  run.scooped.push_back({last});
}

void Supervisor::consolidate(Run& run) {
  run.timer.enter(Phase::scoop);
  ports_.scale->start_vibration(settings_.consolidate_duty, settings_.consolidate_duration);
  ports_.robot->hold(settings_.consolidate_duration);
}

void Supervisor::adjust(Run& run) {
  DispenseResult& r = run.result;
  const double tol = run.tolerance_mg;
  int pours_since_scoop = 0;
  for (;;) {
    run.timer.enter(Phase::adjust);
    if (run.holds_too_little()) {
      // Undershoot: never reported as success; scoop again and adjust what is there then.
      ++r.undershoots;
      run.say(fmt::format("undershoot: {:.2f} mg in the scoop, scooping again", run.inscoop_mg));
      pile_and_scoop(run, run.allow_pile);
      consolidate(run);
      pours_since_scoop = 0;
      continue;
    }
    const double excess = run.inscoop_mg - run.owed_mg();
    if (run.inscoop_mg <= run.stop_mg) break;

    if (run.bulk_pours() && pours_since_scoop < settings_.max_bulk_pours_per_scoop) {
      const BulkPourDecision d =
          decide_bulk_pour(excess, run.inscoop_mg, tol, ports_.pour_model, timing_, settings_);
      if (d.pour) {
        const double started = clock_.now_s();
        const double before = run.inscoop_mg;
        ports_.robot->pour(d.params);
        run.inscoop_mg = measure_inscoop_mg(run);
        ++r.bulk_pours;
        ++pours_since_scoop;
        record(run, started,
               store::PourTrial{.angle_deg = d.params.angle_deg,
                                .accel_factor = d.params.accel_factor,
                                .inscoop_mg = before,
                                .predicted_mg = d.predicted.mean_mg,
                                .poured_mg = before - run.inscoop_mg});
        run.say(
            fmt::format("bulk pour {}: aimed {:.1f} mg (predicted {:.1f} +/- {:.1f}), "
                        "poured {:.2f} mg, {:.2f} mg left",
                        r.bulk_pours, d.desired_pour_mg, d.predicted.mean_mg, d.predicted.sd_mg,
                        before - run.inscoop_mg, run.inscoop_mg));
        continue;
      }
      pours_since_scoop =
          settings_.max_bulk_pours_per_scoop;  // decided against pouring: shake from here on
    }

    if (r.shakes >= cell_.limits.max_shakes)
      throw CellFault(
          fmt::format("gave up after {} shakes with {:.2f} mg in the scoop (target "
                      "{} mg)",
                      r.shakes, run.inscoop_mg, run.owed_mg()));
    // The first shake of a dispense starts the tuner at the tilt the store's shakes at this
    // load flowed at; later shakes go on from where the tuner got.
    if (r.shakes == 0)
      run.tuner = FineTuner(
          settings_,
          first_shake_tilt_deg(store_.trials(TrialKind::shake, cell_.name, cell_.material.name),
                               run.inscoop_mg, settings_),
          tol);
    const ShakeCommand cmd = run.tuner.next(excess);
    const double started = clock_.now_s();
    const double before = run.inscoop_mg;
    ports_.scale->start_vibration(cmd.duty_0_1, cmd.hold);
    ports_.robot->tilt_and_hold(cmd.tilt_deg, cmd.hold);
    run.inscoop_mg = measure_inscoop_mg(run);
    ++r.shakes;
    const double removed = before - run.inscoop_mg;
    record(run, started,
           store::ShakeTrial{
               .tilt_deg = cmd.tilt_deg,
               .duty = cmd.duty_0_1,
               .duration_ms = std::chrono::duration<double, std::milli>(cmd.hold).count(),
               .inscoop_mg = before,
               .removed_mg = removed});
    run.tuner.observe(excess, removed, cmd);
    run.say(fmt::format("shake {} at {:.1f} deg: removed {:.2f} mg, {:.2f} mg in the scoop",
                        r.shakes, cmd.tilt_deg, removed, run.inscoop_mg));
  }
}

void Supervisor::transfer(Run& run) {
  DispenseResult& r = run.result;
  const double tol = run.tolerance_mg;
  run.timer.enter(Phase::transfer);
  run.transferring = true;
  // The result is the settled in-scoop amount by the scale, for every strategy (with the
  // portions already delivered: all the source lost).
  r.dispensed_mg = run.reference_mg - ports_.scale->settled_mass_mg();
  ports_.robot->transfer_to_target();
  r.transfer_check_mg = run.reference_mg - ports_.scale->settled_mass_mg();
  r.error_mg = r.dispensed_mg - run.request.target_mg;
  r.within_tolerance = std::abs(r.error_mg) <= tol;
  if (std::abs(r.transfer_check_mg - r.dispensed_mg) >
      settings_.transfer_check_fraction_of_tolerance * tol) {
    r.within_tolerance = false;
    r.message = fmt::format(
        "transfer check failed: the scoop held {:.2f} mg but the source "
        "decreased by {:.2f} mg",
        r.dispensed_mg, r.transfer_check_mg);
  } else if (!r.within_tolerance) {
    r.message = fmt::format("dispensed {:.2f} mg, outside {} +/- {} mg", r.dispensed_mg,
                            run.request.target_mg, tol);
  }
  run.say(fmt::format("transferred {:.2f} mg (source decreased by {:.2f} mg)", r.dispensed_mg,
                      r.transfer_check_mg));
}

}  // namespace granular::supervisor

namespace granular::supervisor {

DispenseResult dispense_refereed(CellSession& session, CellPorts ports, const CellConfig& cell,
                                 store::TrialStore& store, const DispenseRequest& request,
                                 const SupervisorSettings& settings, const ProgressSink& progress) {
  // Only a strategy that reads the truth gets the probe; the others run as on a real cell.
  if (!reads_truth(request.strategy)) ports.truth = nullptr;
  TruthProbe* referee = session.referee();
  const double before_mg = referee ? referee->in_target_mg() : 0.0;
  Supervisor supervisor(session.clock(), cell, ports, store, settings);
  DispenseResult r = supervisor.dispense(request, progress);
  if (referee) r.true_dispensed_mg = referee->in_target_mg() - before_mg;
  return r;
}

}  // namespace granular::supervisor
