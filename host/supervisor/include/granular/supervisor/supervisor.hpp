#pragma once
// The dispensing supervisor: the paper's method end to end (Fig. 4): assessment, pile
// building, scooping, consolidation, bulk pouring, fine tuning, transfer; every trial
// committed to the store before the next action; online model updates after each dispense;
// recovery from a dispense a crash left unfinished.
#include <functional>
#include <optional>
#include <string>

#include "granular/common/clock.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/expected_time.hpp"
#include "granular/supervisor/ports.hpp"
#include "granular/supervisor/session.hpp"
#include "granular/supervisor/settings.hpp"
#include "granular/supervisor/strategy.hpp"

namespace granular::supervisor {

struct DispenseRequest {
  DispenseRequest() = default;
  DispenseRequest(double target, Strategy s = Strategy::gpr,
                  std::optional<double> tolerance = std::nullopt)
      : target_mg(target), strategy(s), tolerance_mg(tolerance) {}
  double target_mg = 0.0;
  Strategy strategy = Strategy::gpr;
  /// +/- around the target that counts as a hit; empty: the cell's (CellConfig::tolerance_mg).
  /// It drives the whole dispense: the re-scoop and stop rules, the scoop and pour plans and
  /// the shakes' size. Within kMinToleranceMg..kMaxToleranceMg.
  std::optional<double> tolerance_mg;
};

enum class DispenseCase { edge, regular };
[[nodiscard]] const char* to_string(DispenseCase c);

struct DispenseResult {
  std::int64_t dispense_id = 0;
  double target_mg = 0.0;
  double tolerance_mg = 0.0;
  double source_mg = 0.0;          ///< source mass measured at the start
  double dispensed_mg = 0.0;       ///< settled in-scoop amount before the transfer (the scale)
  double transfer_check_mg = 0.0;  ///< the source scale's decrease after the transfer
  /// What the world put in the target: measured by the caller's referee around the
  /// dispense (dispense_refereed), never by the supervisor; empty on a real cell.
  std::optional<double> true_dispensed_mg;
  double error_mg = 0.0;  ///< dispensed - target
  bool within_tolerance = false;
  DispenseCase dispense_case = DispenseCase::regular;
  Strategy strategy = Strategy::gpr;
  double t_p_s = 0, t_s_s = 0, t_d_s = 0, t_t_s = 0, t_o_s = 0;
  int scoops = 0, pile_strokes = 0, bulk_pours = 0, shakes = 0, undershoots = 0;
  int portions = 0;     ///< stalled scoops emptied into the target before the last one
  std::string message;  ///< empty on success; otherwise what went wrong
};

/// The pile-building stop rule of the model strategies: the pile is enough once the scoop
/// the model predicts at it (the view after the latest stroke) brings `needed_mg`.
[[nodiscard]] bool pile_is_enough(const Prediction& at_pile, double needed_mg);

/// Progress lines for a terminal ("scoop 1: 73.2 mg in the scoop").
using ProgressSink = std::function<void(const std::string& line)>;

class Supervisor {
 public:
  /// `ports` must stay valid for the supervisor's life; scale, robot, perception are
  /// required, the models are required for the strategies that use them (uses_models), truth
  /// for oracle (no other strategy reads it; the supervisor never reads it otherwise).
  /// Loads the expected-time model from the store's trials of this cell and material.
  /// Throws std::invalid_argument if a required port is missing.
  Supervisor(Clock& clock, CellConfig cell, CellPorts ports, store::TrialStore& store,
             SupervisorSettings settings = {});

  /// Unfinished dispenses in the store (a crash): empties the scoop into the source, goes
  /// home, re-tares, and marks each as recovered. Returns how many there were. After a
  /// dispense of this cell that was stopped on request (the last one is `aborted`) it
  /// empties the scoop and goes home too (returns 1; the record stays aborted).
  int recover_unfinished();
  /// Whether the recovery motions of recover_unfinished() would run (the CLI asks a person
  /// before they start on a hardware cell). Reads the store only.
  [[nodiscard]] bool needs_recovery() const;

  /// Checks the request against the cell's limits and the source's contents (reads the
  /// scale only; nothing moves). Returns the settled source mass.
  /// Throws granular::UsageError: target outside the limits, a tolerance outside
  /// kMinToleranceMg..kMaxToleranceMg, more than the source holds
  /// minus the reserve, oracle without a truth probe, gpr/oracle without ready models.
  double check_request(const DispenseRequest& request);

  /// Runs one dispense. Refuses (UsageError, before anything moves) as check_request does,
  /// and if unfinished dispenses have not been recovered. Throws CellFault on a cell fault
  /// or when the limits (scoops, shakes) run out; the store then holds the dispense as
  /// failed. Throws granular::Aborted when a stop is requested (common/stop.hpp): the motor
  /// is stopped by a board command and the store holds the dispense as aborted with what
  /// had been delivered to the target. After a successful dispense the models take its trials
  /// (online update).
  DispenseResult dispense(const DispenseRequest& request, const ProgressSink& progress = {});

  [[nodiscard]] const TimingModel& timing() const { return timing_; }
  [[nodiscard]] const CellConfig& cell() const { return cell_; }

 private:
  struct Run;
  SceneAssessment assess(Run& run, double container_mg);
  /// The scoop path at a built pile: the approach from behind its foot (settings).
  void approach_pile(SceneAssessment& scene);
  void choose_scoop_path(const Run& run, SceneAssessment& scene, double container_mg) const;
  [[nodiscard]] bool scoops_brought_nothing(const Run& run) const;
  double measure_source_mg(const Run& run);
  double measure_inscoop_mg(const Run& run);
  /// Commits a trial of this dispense that began at `started_s` and ends now, then lets the
  /// timing model and (scoops into an empty scoop, pours) the models take it.
  void record(Run& run, double started_s, const store::TrialData& data);
  /// Scoops until the scoop no longer holds too little: each round a view, the score to
  /// build, a pile (edge case, empty scoop), one scoop, and (edge case) a stalled source's
  /// portion. Throws CellFault when the cell's scoops run out.
  void pile_and_scoop(Run& run, bool allow_pile);
  /// Throws CellFault once the cell's limits.max_scoops scoops have been made.
  void give_up_without_scoops_left(const Run& run) const;
  /// The scoop counts as empty (under SupervisorSettings::empty_scoop_fraction_of_tolerance
  /// x tolerance); as holding material above it.
  [[nodiscard]] bool scoop_counts_empty(const Run& run) const;
  [[nodiscard]] bool scoop_holds_material(const Run& run) const;
  /// The distribution score to build the pile to before the next scoop: the present score
  /// (regular case), the scoop plan's (gpr, oracle), or as far as strokes go (baseline, and
  /// after a portion).
  double score_to_build(Run& run, double container_mg, bool allow_pile);
  /// Pile strokes, each re-perceived, until the pile is enough: for the model strategies
  /// when the scoop model's prediction at the new view brings what the request still needs
  /// (pile_is_enough), for the baselines when the score reaches `score_needed` or stops
  /// improving (`pile_patience`); or when the cell's strokes run out or no candidate stroke
  /// (of perception's gathering sequence) is left.
  void build_pile(Run& run, double container_mg, double score_needed);
  /// One pile stroke (the first candidate), re-scored and recorded: the score's gain, or
  /// nothing if the arm refused it (the candidate is dropped; nothing moved).
  std::optional<double> stroke_once(Run& run, double container_mg);
  /// One scoop into a fresh band, weighed and recorded; the view is stale after it.
  void scoop_once(Run& run, double container_mg);
  /// Scoops along perception's path, or, if a scoop of this dispense already took that
  /// band, along the path turned about the centre to an untaken band (see supervisor.cpp).
  void scoop_fresh_band(Run& run);
  /// Why the source counts as stalled: the recent re-scoops' mean gain and what is missing.
  struct Stall {
    double recent_gain_mg = 0.0;
    double missing_mg = 0.0;
  };
  /// The stall decision (edge case): the last `portion_window` re-scoops gain so little that
  /// the scoops left cannot make up what is missing, and a portion is still allowed.
  [[nodiscard]] std::optional<Stall> stalled(const Run& run) const;
  /// Empties the scoop into the target as a portion (weighed as the source's loss) and lets
  /// the next view choose a new pile point; the dispense then owes the rest.
  void deliver_portion(Run& run, const Stall& stall);
  /// Drops the candidate strokes of the current view that repeat a stroke of this dispense.
  void pass_over_strokes_made(Run& run) const;
  void consolidate(Run& run);
  void adjust(Run& run);
  void transfer(Run& run);

  Clock& clock_;
  CellConfig cell_;
  CellPorts ports_;
  store::TrialStore& store_;
  SupervisorSettings settings_;
  TimingModel timing_;
};

/// Whether a dispense on `cell` would first run the crash-recovery motions
/// (Supervisor::recover_unfinished): the store holds an unfinished dispense, or the cell's
/// last dispense was stopped on request (aborted). Reads the store only.
[[nodiscard]] bool needs_recovery(const store::TrialStore& store, const std::string& cell);
/// The store's last dispense of `cell` was stopped on request.
[[nodiscard]] bool last_dispense_aborted(const store::TrialStore& store, const std::string& cell);

/// One dispense as the CLI and the bench run it: the supervisor gets `ports` without the truth
/// probe unless the strategy reads the truth (oracle), so gpr and the baselines decide as on a
/// real cell; the session's referee (the simulated world's truth, if any) measures
/// result.true_dispensed_mg around the dispense. Throws as Supervisor::dispense does.
[[nodiscard]] DispenseResult dispense_refereed(CellSession& session, CellPorts ports,
                                               const CellConfig& cell, store::TrialStore& store,
                                               const DispenseRequest& request,
                                               const SupervisorSettings& settings = {},
                                               const ProgressSink& progress = {});

/// The store's record of `result`, a dispense on `cell` with `material` now in `state`: the
/// request (strategy, target, tolerance, source), the result fields and the message; its id is
/// `result.dispense_id`. The one place a DispenseResult becomes a DispenseRecord (the store
/// sets the start and finish times). Does not fail.
[[nodiscard]] store::DispenseRecord to_dispense_record(const DispenseResult& result,
                                                       const std::string& cell,
                                                       const std::string& material,
                                                       store::DispenseState state);

/// The JSON object `granular dispense --json` prints (keys: target_mg, dispensed_mg,
/// true_dispensed_mg, error_mg, within_tolerance, case, strategy, t_o_s, t_p_s, t_s_s, t_d_s,
/// t_t_s, scoops, pile_strokes, bulk_pours, shakes, and more; a value that is not finite is
/// null). The one place a DispenseResult becomes JSON; the bench's rows reuse it.
[[nodiscard]] std::string to_json(const DispenseResult& result);

}  // namespace granular::supervisor
