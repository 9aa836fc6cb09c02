#pragma once
// The records the trial store holds. Plain values; the store owns no behaviour beyond them.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace granular::store {

/// What kind of physical action a trial was.
enum class TrialKind { scoop, stroke, pour, shake };

/// "scoop", "stroke", "pour", "shake".
[[nodiscard]] const char* to_string(TrialKind kind);
/// Inverse of to_string(). Throws std::invalid_argument for an unknown name.
[[nodiscard]] TrialKind trial_kind_from_string(const std::string& name);

/// One physical action with its inputs and its measured outcome. Inputs and outcomes are
/// named values whose names carry their unit, by kind:
///   scoop:  inputs {score, container_mg, inscoop_before_mg}        outcome {scooped_mg}
///   stroke: inputs {score_before, container_mg}                    outcome {score_after}
///   pour:   inputs {angle_deg, accel_factor, inscoop_mg}           outcome {poured_mg}
///   shake:  inputs {tilt_deg, duty, duration_ms, inscoop_mg}       outcome {removed_mg}
struct TrialRecord {
  std::int64_t id = 0;                      ///< assigned by the store
  std::optional<std::int64_t> dispense_id;  ///< the dispense it belongs to; none in training
  TrialKind kind = TrialKind::scoop;
  std::string cell;         ///< cell name (models are per cell + material)
  std::string material;     ///< material name
  bool training = false;    ///< collected by `granular train`
  double started_s = 0.0;   ///< clock time when the action began
  double duration_s = 0.0;  ///< action plus the scale wait that measured it
  std::map<std::string, double> inputs;
  std::map<std::string, double> outcome;
};

/// A scoop trial into an empty scoop: what the scoop model predicts from the pile score.
/// A re-scoop's gain into a part-full scoop is another process (the load spills, the dive
/// is shallower) and stays out of it. Scoop trials without `inscoop_before_mg` count as
/// into an empty scoop (training trials always are).
[[nodiscard]] inline bool is_scoop_into_empty(const TrialRecord& t) {
  if (t.kind != TrialKind::scoop) return false;
  const auto it = t.inputs.find("inscoop_before_mg");
  return it == t.inputs.end() || it->second < 0.5;
}

/// The state of a dispense in the store.
enum class DispenseState { running, succeeded, failed, recovered };
[[nodiscard]] const char* to_string(DispenseState state);
/// Throws std::invalid_argument for an unknown name.
[[nodiscard]] DispenseState dispense_state_from_string(const std::string& name);

/// A dispense request and (once finished) its result.
struct DispenseRecord {
  std::int64_t id = 0;  ///< assigned by the store
  std::string cell;
  std::string material;
  std::string strategy;
  double target_mg = 0.0;
  double tolerance_mg = 1.0;
  DispenseState state = DispenseState::running;
  std::string started_utc;   ///< ISO 8601, set by the store
  std::string finished_utc;  ///< empty while running
  // Result (meaningful once state != running).
  std::string case_kind;                    ///< "edge" or "regular"
  double source_mg = 0.0;                   ///< source mass measured at the start
  double dispensed_mg = 0.0;                ///< settled in-scoop amount before the transfer
  std::optional<double> true_dispensed_mg;  ///< simulated cell only
  double error_mg = 0.0;
  bool within_tolerance = false;
  double t_p_s = 0.0, t_s_s = 0.0, t_d_s = 0.0, t_t_s = 0.0, t_o_s = 0.0;
  int scoops = 0, pile_strokes = 0, bulk_pours = 0, shakes = 0;
  std::string message;  ///< why it failed or how it was recovered
};

}  // namespace granular::store
