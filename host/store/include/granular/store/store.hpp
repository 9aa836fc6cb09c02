#pragma once
// TrialStore: the SQLite file of trials and dispenses.
//
// Durability: the file runs in WAL mode with synchronous=FULL and every write is its own
// transaction, committed before the call returns. A process killed at any moment loses no
// record that a call had returned for; a half-written transaction is rolled back by SQLite
// on the next open. Not thread-safe: one TrialStore per thread (several processes may open
// the same file; SQLite serialises their writes, a busy file is waited for up to 5 s).
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granular/store/dosing.hpp"
#include "granular/store/records.hpp"

namespace granular::store {

class SqliteHandle;

/// How the models of one cell and material are fitted, as the last `granular train` chose:
/// every later command that fits them (dispense, serve, bench, status) does the same.
struct ModelChoice {
  /// Fitted with a prior from the store's other materials on the cell (gpr/transfer.hpp).
  bool transfer = false;
  /// What `train --transfer` found to transfer from ("A (100 trials), B (40 trials)"); empty
  /// without transfer.
  std::string transferred_from;
  std::string recorded_utc;  ///< set by the store
};

class TrialStore {
 public:
  /// Opens (creating if missing, with its parent directories) the store at `path`, switches
  /// it to WAL, creates the schema if new, and runs SQLite's integrity check.
  /// Throws granular::UsageError if the path cannot be opened or is not a store of this
  /// program (wrong schema version, not a SQLite file), granular::CellFault if the
  /// integrity check fails (the message names the file and SQLite's findings).
  explicit TrialStore(const std::filesystem::path& path);
  ~TrialStore();
  TrialStore(const TrialStore&) = delete;
  TrialStore& operator=(const TrialStore&) = delete;
  TrialStore(TrialStore&&) noexcept;
  TrialStore& operator=(TrialStore&&) noexcept;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  /// Records a new dispense in state `running` (its id and start time are set by the store)
  /// and returns its id. Committed before it returns.
  std::int64_t begin_dispense(const DispenseRecord& request);
  /// Stores the result of dispense `record.id` (state, result fields, finish time).
  /// Throws std::invalid_argument if no such dispense exists.
  void finish_dispense(const DispenseRecord& record);
  /// Marks a dispense left `running` by a crash as `recovered`, with `message`.
  /// Throws std::invalid_argument if no such dispense exists.
  void mark_recovered(std::int64_t dispense_id, const std::string& message);
  /// Dispenses in state `running` (begun and never finished: a crash), oldest first.
  [[nodiscard]] std::vector<DispenseRecord> unfinished_dispenses() const;
  /// All dispenses, oldest first.
  [[nodiscard]] std::vector<DispenseRecord> dispenses() const;
  /// One dispense; nullopt if there is none with that id.
  [[nodiscard]] std::optional<DispenseRecord> dispense(std::int64_t id) const;

  /// Appends a trial (its id is set by the store) and returns the id. Committed before it
  /// returns. Throws std::invalid_argument if a value is not finite.
  std::int64_t add_trial(const TrialRecord& trial);
  /// Trials of `kind` recorded on `cell` with `material`, oldest first. The stored columns
  /// keep schema 1's layout (src/trial_columns.hpp): a scoop stored without
  /// `inscoop_before_mg` reads as into an empty scoop. Throws granular::CellFault naming the
  /// trial if one cannot be read (a value of its kind missing, a column not a JSON object).
  [[nodiscard]] std::vector<TrialRecord> trials(TrialKind kind, const std::string& cell,
                                                const std::string& material) const;
  /// All trials, oldest first. Throws as trials() does.
  [[nodiscard]] std::vector<TrialRecord> all_trials() const;
  [[nodiscard]] std::size_t trial_count(TrialKind kind, const std::string& cell,
                                        const std::string& material) const;

  /// Writes all trials as CSV (header + one row per trial; inputs and outcomes flattened to
  /// one column per stored name that occurs, `in_NAME` and `out_NAME`, empty where a trial
  /// lacks it: another kind's name, or a pour without `predicted_mg`). Throws as trials().
  void export_trials_csv(std::ostream& out) const;
  /// Writes all dispenses as CSV (header + one row per dispense).
  void export_dispenses_csv(std::ostream& out) const;

  /// A copy of the whole store at `destination` (SQLite's VACUUM INTO: consistent, compact).
  /// Throws granular::UsageError if `destination` exists, CellFault if SQLite fails.
  void copy_to(const std::filesystem::path& destination) const;
  /// The SHA-256 (64 hex digits) of the trials' content: the trials CSV (export_trials_csv),
  /// which holds every trial's cell, material, kind, times and values. Two stores with the
  /// same trials have the same digest whatever their files' bytes.
  [[nodiscard]] std::string trials_sha256() const;

  /// Records (replacing any earlier one) how the models of `cell` / `material` are fitted.
  void record_model_choice(const std::string& cell, const std::string& material,
                           const ModelChoice& choice);
  /// The choice recorded for `cell` / `material`; nullopt if none was (the plain fit).
  [[nodiscard]] std::optional<ModelChoice> model_choice(const std::string& cell,
                                                        const std::string& material) const;

  // Dosing jobs and records (dosing.hpp). Each call is one transaction.
  /// Queues a job (state queued; its id and created_at set by the store); returns the id.
  std::int64_t add_job(const Job& job);
  /// One job; nullopt if there is none with that id.
  [[nodiscard]] std::optional<Job> job(std::int64_t id) const;
  /// All jobs, oldest first.
  [[nodiscard]] std::vector<Job> jobs() const;
  /// Jobs in `state`, oldest first.
  [[nodiscard]] std::vector<Job> jobs_in(JobState state) const;
  /// Cancels a queued job: true if it was queued (now cancelled), false if it is in another
  /// state (nothing changes). Throws std::invalid_argument if there is no such job.
  bool cancel_job(std::int64_t id);
  /// Takes the oldest queued job and marks it running (started_at set), in one immediate
  /// transaction: two workers never take the same job. nullopt if none is queued.
  std::optional<Job> claim_next_job();
  /// Notes the supervisor's dispense of a running job.
  void set_job_dispense(std::int64_t job_id, std::int64_t dispense_id);
  /// Ends a running job in `job.state` (a final state) with its outcome fields, and appends
  /// `record` (its job_id, outcome and ended_at are set from the job) in the same
  /// transaction. Returns the record as stored (id and hashes set).
  /// Throws std::invalid_argument if the job is not running or the state is not final.
  DosingRecord finish_job(const Job& job, DosingRecord record);

  /// Appends a dosing record at the end of the chain (id, prev_sha256 and sha256 set by the
  /// store) and returns it as stored. The records are append-only: the store refuses any
  /// UPDATE or DELETE of them (triggers; SQLite's error says "append-only").
  DosingRecord append_dosing_record(DosingRecord record);
  /// Dosing records, oldest first, filtered.
  [[nodiscard]] std::vector<DosingRecord> dosing_records(const RecordsFilter& filter = {}) const;
  /// Re-computes every record's hash and checks the chain; the first record that does not
  /// hold is named.
  [[nodiscard]] RecordsVerification verify_records() const;
  /// Writes the (filtered) records as CSV: a header and one row per record, the balance as
  /// two columns (balance_identity, balance_calibration_date).
  void export_records_csv(std::ostream& out, const RecordsFilter& filter = {}) const;

 private:
  std::filesystem::path path_;
  std::unique_ptr<SqliteHandle> db_;
};

/// The default store file: $GRANULAR_STORE if set, else
/// $XDG_DATA_HOME/granular/store.sqlite, else ~/.local/share/granular/store.sqlite.
[[nodiscard]] std::filesystem::path default_store_path();

}  // namespace granular::store
