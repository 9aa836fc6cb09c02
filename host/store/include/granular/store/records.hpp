#pragma once
// The records the trial store holds. Plain values; the store owns no behaviour beyond them.
//
// A trial is a TrialRecord: the fields every trial has (TrialHeader) and its kind's typed
// inputs and outcome (TrialData, one struct per kind). How they are written to and read from
// the store's columns is the store's business (host/store/src/trial_columns.cpp), so no
// caller names a field by a string.
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

namespace granular::store {

/// What kind of physical action a trial was.
enum class TrialKind { scoop, stroke, pour, shake };

/// "scoop", "stroke", "pour", "shake".
[[nodiscard]] const char* to_string(TrialKind kind);
/// Inverse of to_string(). Throws std::invalid_argument for an unknown name.
[[nodiscard]] TrialKind trial_kind_from_string(const std::string& name);

/// What every trial has, whatever its kind.
struct TrialHeader {
  std::int64_t id = 0;                        ///< assigned by the store
  std::optional<std::int64_t> dispense_id{};  ///< the dispense it belongs to; none in training
  std::string cell{};                         ///< cell name (models are per cell + material)
  std::string material{};                     ///< material name
  bool training = false;                      ///< collected by `granular train`
  double started_s = 0.0;                     ///< clock time when the action began
  double duration_s = 0.0;                    ///< action plus the scale wait that measured it

  /// Equal when every field is (exactly).
  friend bool operator==(const TrialHeader&, const TrialHeader&) = default;
};

/// A scoop along the planned path. Inputs: the view's pile score, the source mass, what the
/// scoop already held; outcome: what the scoop gained.
struct ScoopTrial {
  double score = 0.0;              ///< distribution score of the view scooped
  double container_mg = 0.0;       ///< source container mass before the scoop
  double inscoop_before_mg = 0.0;  ///< in the scoop before it (0: into an empty scoop)
  /// The seen inputs of the path scooped, from the view's mass map (perception's
  /// scoop_inputs); none in trials stored before they were recorded, or without a camera.
  std::optional<double> swept_mg{};             ///< mass on the band the blade swept
  std::optional<double> lip_height_mm{};        ///< material height under the lip's window
  std::optional<double> path_in_material_mm{};  ///< the path's length through material
  double scooped_mg = 0.0;                      ///< outcome: what the scoop gained

  /// Equal when every field is (exactly).
  friend bool operator==(const ScoopTrial&, const ScoopTrial&) = default;
};

/// A pile stroke. Inputs: the score before it and the source mass; outcome: the score after.
struct StrokeTrial {
  double score_before = 0.0;  ///< distribution score before the stroke
  double container_mg = 0.0;  ///< source container mass
  double score_after = 0.0;   ///< outcome: distribution score after the stroke

  /// Equal when every field is (exactly).
  friend bool operator==(const StrokeTrial&, const StrokeTrial&) = default;
};

/// A bulk pour. Inputs: angle, acceleration factor, what the scoop held (and, in a
/// dispense, what the pour model predicted); outcome: what it poured off.
struct PourTrial {
  double angle_deg = 0.0;
  double accel_factor = 0.0;
  double inscoop_mg = 0.0;               ///< in the scoop before the pour
  std::optional<double> predicted_mg{};  ///< the pour model's mean; none in training
  double poured_mg = 0.0;                ///< outcome: what the scoop lost

  /// Equal when every field is (exactly).
  friend bool operator==(const PourTrial&, const PourTrial&) = default;
};

/// A shake (vibration at a tilt). Inputs: tilt, motor duty, hold, what the scoop held;
/// outcome: what it removed.
struct ShakeTrial {
  double tilt_deg = 0.0;
  double duty = 0.0;         ///< vibration motor duty, 0-1
  double duration_ms = 0.0;  ///< hold at the tilt
  double inscoop_mg = 0.0;   ///< in the scoop before the shake
  double removed_mg = 0.0;   ///< outcome: what the scoop lost

  /// Equal when every field is (exactly).
  friend bool operator==(const ShakeTrial&, const ShakeTrial&) = default;
};

/// A trial's kind-specific inputs and outcome; the alternatives are in TrialKind's order.
using TrialData = std::variant<ScoopTrial, StrokeTrial, PourTrial, ShakeTrial>;

/// The kind whose struct `data` holds.
[[nodiscard]] inline TrialKind kind_of(const TrialData& data) {
  return static_cast<TrialKind>(data.index());
}

/// One physical action: the common fields (TrialHeader) and its typed inputs and outcome.
/// Build one as `TrialRecord{header, ScoopTrial{...}}`.
struct TrialRecord : TrialHeader {
  TrialData data{};

  [[nodiscard]] TrialKind kind() const { return kind_of(data); }
  /// The kind's struct, or nullptr if the trial is of another kind.
  template <class Trial>
  [[nodiscard]] const Trial* get_if() const {
    return std::get_if<Trial>(&data);
  }
  /// The kind's struct. Throws std::bad_variant_access if the trial is of another kind.
  template <class Trial>
  [[nodiscard]] const Trial& get() const {
    return std::get<Trial>(data);
  }
};

/// A scoop trial into an empty scoop: what the scoop model predicts from the pile score.
/// A re-scoop's gain into a part-full scoop is another process (the load spills, the dive
/// is shallower) and stays out of it. Stored scoop trials without `inscoop_before_mg` read
/// as 0, into an empty scoop (training trials always are).
[[nodiscard]] inline bool is_scoop_into_empty(const TrialRecord& t) {
  const auto* scoop = t.get_if<ScoopTrial>();
  return scoop && scoop->inscoop_before_mg < 0.5;
}

/// The state of a dispense in the store. `aborted`: stopped on request (Ctrl-C, SIGTERM,
/// `granular stop`); its result fields hold what had been delivered to the target.
enum class DispenseState { running, succeeded, failed, recovered, aborted };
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
