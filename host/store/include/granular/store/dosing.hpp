#pragma once
// The lab-instrument side of the store: dosing jobs (a queue that survives a crash) and
// dosing records (one per dose that ended; append-only and hash-chained, for an audit).
//
// A job is mutable (its state moves queued -> running -> done | failed | aborted, or
// queued -> cancelled, or running -> interrupted after a crash). A dosing record is written
// once, when its job ends; SQLite triggers refuse UPDATE and DELETE on the records' table,
// and each record holds the SHA-256 of the one before it (`prev_sha256`, 64 zeros for the
// first) and its own (`sha256`: of its canonical JSON without the `sha256` key), so an edit
// made behind the triggers' back (a tool that drops them) is found by verify_records().
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace granular::store {

/// The states of a dosing job.
enum class JobState { queued, running, done, failed, aborted, interrupted, cancelled };
/// "queued", "running", "done", "failed", "aborted", "interrupted", "cancelled".
[[nodiscard]] const char* to_string(JobState state);
/// Inverse of to_string(). Throws std::invalid_argument for an unknown name.
[[nodiscard]] JobState job_state_from_string(const std::string& name);
/// True for the states a job never leaves (all but queued and running).
[[nodiscard]] bool is_final(JobState state);

/// One dosing job: the request and, once it ended, its outcome.
struct Job {
  std::int64_t id = 0;  ///< assigned by the store
  std::string sample_id;
  double target_mg = 0.0;
  double tolerance_mg = 0.0;
  int target_position = 0;  ///< index into the cell's rack of target positions
  std::string operator_name;
  std::string lot;
  std::string strategy;
  JobState state = JobState::queued;
  std::string created_at;  ///< ISO 8601 UTC, set by the store
  std::string started_at;  ///< empty until it runs
  std::string ended_at;    ///< empty until it ends
  // Outcome (meaningful once the job ended).
  std::optional<std::int64_t> dispense_id;  ///< the supervisor's dispense, if one began
  std::optional<std::int64_t> record_id;    ///< its dosing record
  std::optional<double> dispensed_mg;       ///< by the scale
  std::optional<double> true_dispensed_mg;  ///< simulated cell only (the referee)
  bool within_tolerance = false;
  double cell_duration_s = 0.0;  ///< on the cell's clock (virtual time on the simulated cell)
  std::string message;           ///< why it failed, was aborted or interrupted
};

/// One dose as an auditor sees it. The JSON keys (dosing_record_json) are the field names,
/// with `operator` for operator_name and `balance` an object {identity, calibration_date}.
struct DosingRecord {
  std::int64_t id = 0;      ///< assigned by the store
  std::int64_t job_id = 0;  ///< the job it closes
  std::string sample_id;
  std::string operator_name;
  std::string lot;
  std::string material;
  double target_mg = 0.0;
  double tolerance_mg = 0.0;
  int target_position = 0;
  std::optional<double> dispensed_mg;  ///< by the scale; none if the dose never got a result
  bool within_tolerance = false;
  std::string outcome;     ///< the job's final state: done, failed, aborted, interrupted
  std::string started_at;  ///< ISO 8601 UTC
  std::string ended_at;    ///< ISO 8601 UTC
  std::string strategy;
  std::string balance_identity;
  std::string balance_calibration_date;
  std::string software_version;
  std::string prev_sha256;  ///< set by the store: the previous record's sha256
  std::string sha256;       ///< set by the store
};

/// The canonical JSON of `record` (keys sorted, no spaces): with the `sha256` key if
/// `with_sha256`, without it for the text the hash is taken of.
[[nodiscard]] std::string dosing_record_json(const DosingRecord& record, bool with_sha256 = true);
/// The SHA-256 (64 hex digits) a record must carry: of dosing_record_json(record, false).
[[nodiscard]] std::string dosing_record_sha256(const DosingRecord& record);

/// What verify_records() found.
struct RecordsVerification {
  std::size_t records = 0;  ///< how many records were checked
  /// The first record that does not hold: its id, and why (its hash does not match its
  /// content, or its prev_sha256 is not the previous record's hash, or a record is missing).
  std::optional<std::int64_t> first_bad_id;
  std::string problem;
  [[nodiscard]] bool ok() const { return !first_bad_id; }
};

/// Filter of dosing_records(): both optional. `since`: records that ended at or after it
/// (an ISO 8601 UTC time or date, compared as text in the store's format).
struct RecordsFilter {
  std::string since;
  std::string sample_id;
};

}  // namespace granular::store
