// Dosing jobs and the hash-chained dosing records (dosing.hpp).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <stdexcept>

#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"
#include "sha256_hex.hpp"
#include "sqlite_handle.hpp"
#include "utc_time.hpp"

namespace granular::store {

namespace {

const std::string kGenesisSha256(64, '0');

constexpr const char* kJobColumns =
    "id, sample_id, target_mg, tolerance_mg, target_position, operator, lot, strategy, state, "
    "created_at, started_at, ended_at, dispense_id, record_id, dispensed_mg, true_dispensed_mg, "
    "within_tolerance, cell_duration_s, message";

constexpr const char* kRecordColumns =
    "id, job_id, sample_id, operator, lot, material, target_mg, tolerance_mg, target_position, "
    "dispensed_mg, within_tolerance, outcome, started_at, ended_at, strategy, balance_identity, "
    "balance_calibration_date, software_version, prev_sha256, sha256";

std::optional<double> optional_double(const Statement& s, int column) {
  if (s.column_is_null(column)) return std::nullopt;
  return s.column_double(column);
}

std::optional<std::int64_t> optional_int(const Statement& s, int column) {
  if (s.column_is_null(column)) return std::nullopt;
  return s.column_int(column);
}

Job read_job(const Statement& s) {
  Job j;
  j.id = s.column_int(0);
  j.sample_id = s.column_text(1);
  j.target_mg = s.column_double(2);
  j.tolerance_mg = s.column_double(3);
  j.target_position = static_cast<int>(s.column_int(4));
  j.operator_name = s.column_text(5);
  j.lot = s.column_text(6);
  j.strategy = s.column_text(7);
  j.state = job_state_from_string(s.column_text(8));
  j.created_at = s.column_text(9);
  j.started_at = s.column_text(10);
  j.ended_at = s.column_text(11);
  j.dispense_id = optional_int(s, 12);
  j.record_id = optional_int(s, 13);
  j.dispensed_mg = optional_double(s, 14);
  j.true_dispensed_mg = optional_double(s, 15);
  j.within_tolerance = s.column_int(16) != 0;
  j.cell_duration_s = s.column_double(17);
  j.message = s.column_text(18);
  return j;
}

DosingRecord read_record(const Statement& s) {
  DosingRecord r;
  r.id = s.column_int(0);
  r.job_id = s.column_int(1);
  r.sample_id = s.column_text(2);
  r.operator_name = s.column_text(3);
  r.lot = s.column_text(4);
  r.material = s.column_text(5);
  r.target_mg = s.column_double(6);
  r.tolerance_mg = s.column_double(7);
  r.target_position = static_cast<int>(s.column_int(8));
  r.dispensed_mg = optional_double(s, 9);
  r.within_tolerance = s.column_int(10) != 0;
  r.outcome = s.column_text(11);
  r.started_at = s.column_text(12);
  r.ended_at = s.column_text(13);
  r.strategy = s.column_text(14);
  r.balance_identity = s.column_text(15);
  r.balance_calibration_date = s.column_text(16);
  r.software_version = s.column_text(17);
  r.prev_sha256 = s.column_text(18);
  r.sha256 = s.column_text(19);
  return r;
}

/// BEGIN IMMEDIATE ... COMMIT, rolled back if left by an exception.
class Transaction {
 public:
  explicit Transaction(SqliteHandle& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!committed_) {
      try {
        db_.exec("ROLLBACK");
      } catch (const std::exception&) {  // nothing more can be done here
      }
    }
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    db_.exec("COMMIT");
    committed_ = true;
  }

 private:
  SqliteHandle& db_;
  bool committed_ = false;
};

}  // namespace

const char* to_string(JobState state) {
  switch (state) {
    case JobState::queued:
      return "queued";
    case JobState::running:
      return "running";
    case JobState::done:
      return "done";
    case JobState::failed:
      return "failed";
    case JobState::aborted:
      return "aborted";
    case JobState::interrupted:
      return "interrupted";
    case JobState::cancelled:
      return "cancelled";
  }
  return "?";
}

JobState job_state_from_string(const std::string& name) {
  for (JobState s : {JobState::queued, JobState::running, JobState::done, JobState::failed,
                     JobState::aborted, JobState::interrupted, JobState::cancelled})
    if (name == to_string(s)) return s;
  throw std::invalid_argument("unknown job state: " + name);
}

bool is_final(JobState state) {
  return state != JobState::queued && state != JobState::running;
}

std::string dosing_record_json(const DosingRecord& r, bool with_sha256) {
  // nlohmann::json keeps an object's keys sorted: the text is canonical for the hash.
  nlohmann::json j = {
      {"id", r.id},
      {"job_id", r.job_id},
      {"sample_id", r.sample_id},
      {"operator", r.operator_name},
      {"lot", r.lot},
      {"material", r.material},
      {"target_mg", r.target_mg},
      {"tolerance_mg", r.tolerance_mg},
      {"target_position", r.target_position},
      {"dispensed_mg", r.dispensed_mg ? nlohmann::json(*r.dispensed_mg) : nlohmann::json()},
      {"within_tolerance", r.within_tolerance},
      {"outcome", r.outcome},
      {"started_at", r.started_at},
      {"ended_at", r.ended_at},
      {"strategy", r.strategy},
      {"balance",
       {{"identity", r.balance_identity}, {"calibration_date", r.balance_calibration_date}}},
      {"software_version", r.software_version},
      {"prev_sha256", r.prev_sha256},
  };
  if (with_sha256) j["sha256"] = r.sha256;
  return j.dump();
}

std::string dosing_record_sha256(const DosingRecord& record) {
  return detail::sha256_hex(dosing_record_json(record, false));
}

std::int64_t TrialStore::add_job(const Job& job) {
  Statement s(db_->get(),
              "INSERT INTO jobs (sample_id, target_mg, tolerance_mg, target_position, operator, "
              "lot, strategy, state, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, 'queued', ?)");
  s.bind(1, job.sample_id).bind(2, job.target_mg).bind(3, job.tolerance_mg);
  s.bind(4, job.target_position).bind(5, job.operator_name).bind(6, job.lot);
  s.bind(7, job.strategy).bind(8, detail::utc_now_iso());
  s.run();
  return db_->last_insert_id();
}

std::optional<Job> TrialStore::job(std::int64_t id) const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM jobs WHERE id=?", kJobColumns).c_str());
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

std::vector<Job> TrialStore::jobs() const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM jobs ORDER BY id", kJobColumns).c_str());
  std::vector<Job> out;
  while (s.step()) out.push_back(read_job(s));
  return out;
}

std::vector<Job> TrialStore::jobs_in(JobState state) const {
  Statement s(db_->get(),
              fmt::format("SELECT {} FROM jobs WHERE state=? ORDER BY id", kJobColumns).c_str());
  s.bind(1, std::string(to_string(state)));
  std::vector<Job> out;
  while (s.step()) out.push_back(read_job(s));
  return out;
}

bool TrialStore::cancel_job(std::int64_t id) {
  Transaction tx(*db_);
  if (!job(id)) throw std::invalid_argument(fmt::format("no job with id {}", id));
  Statement s(db_->get(),
              "UPDATE jobs SET state='cancelled', ended_at=? WHERE id=? AND state='queued'");
  s.bind(1, detail::utc_now_iso()).bind(2, id);
  s.run();
  const bool cancelled = db_->changes() == 1;
  tx.commit();
  return cancelled;
}

std::optional<Job> TrialStore::claim_next_job() {
  Transaction tx(*db_);
  Statement next(db_->get(), "SELECT min(id) FROM jobs WHERE state='queued'");
  if (!next.step() || next.column_is_null(0)) return std::nullopt;
  const std::int64_t id = next.column_int(0);
  Statement s(db_->get(), "UPDATE jobs SET state='running', started_at=? WHERE id=?");
  s.bind(1, detail::utc_now_iso()).bind(2, id);
  s.run();
  std::optional<Job> claimed = job(id);
  tx.commit();
  return claimed;
}

void TrialStore::set_job_dispense(std::int64_t job_id, std::int64_t dispense_id) {
  Statement s(db_->get(), "UPDATE jobs SET dispense_id=? WHERE id=?");
  s.bind(1, dispense_id).bind(2, job_id);
  s.run();
  if (db_->changes() != 1) throw std::invalid_argument(fmt::format("no job with id {}", job_id));
}

DosingRecord TrialStore::finish_job(const Job& j, DosingRecord record) {
  if (!is_final(j.state) || j.state == JobState::cancelled)
    throw std::invalid_argument(
        fmt::format("job {}: {} is not a state a running job ends in", j.id, to_string(j.state)));
  Transaction tx(*db_);
  const std::optional<Job> stored = job(j.id);
  if (!stored || stored->state != JobState::running)
    throw std::invalid_argument(fmt::format("job {} is not running", j.id));
  const std::string ended = detail::utc_now_iso();
  record.job_id = j.id;
  record.outcome = to_string(j.state);
  if (record.started_at.empty()) record.started_at = stored->started_at;
  record.ended_at = ended;
  record = append_dosing_record(std::move(record));
  Statement s(db_->get(),
              "UPDATE jobs SET state=?, ended_at=?, dispense_id=?, record_id=?, dispensed_mg=?, "
              "true_dispensed_mg=?, within_tolerance=?, cell_duration_s=?, message=? WHERE id=?");
  s.bind(1, std::string(to_string(j.state))).bind(2, ended);
  if (j.dispense_id)
    s.bind(3, *j.dispense_id);
  else
    s.bind_null(3);
  s.bind(4, record.id).bind(5, j.dispensed_mg).bind(6, j.true_dispensed_mg);
  s.bind(7, j.within_tolerance ? 1 : 0).bind(8, j.cell_duration_s).bind(9, j.message);
  s.bind(10, j.id);
  s.run();
  tx.commit();
  return record;
}

DosingRecord TrialStore::append_dosing_record(DosingRecord r) {
  // Inside finish_job's transaction, or its own (SQLite nests nothing: SAVEPOINT does).
  db_->exec("SAVEPOINT append_record");
  try {
    Statement last(db_->get(), "SELECT id, sha256 FROM dosing_records ORDER BY id DESC LIMIT 1");
    if (last.step()) {
      r.id = last.column_int(0) + 1;
      r.prev_sha256 = last.column_text(1);
    } else {
      r.id = 1;
      r.prev_sha256 = kGenesisSha256;
    }
    r.sha256 = dosing_record_sha256(r);
    Statement s(db_->get(), fmt::format("INSERT INTO dosing_records ({}) VALUES (?, ?, ?, ?, ?, "
                                        "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                        kRecordColumns)
                                .c_str());
    s.bind(1, r.id).bind(2, r.job_id).bind(3, r.sample_id).bind(4, r.operator_name);
    s.bind(5, r.lot).bind(6, r.material).bind(7, r.target_mg).bind(8, r.tolerance_mg);
    s.bind(9, r.target_position).bind(10, r.dispensed_mg).bind(11, r.within_tolerance ? 1 : 0);
    s.bind(12, r.outcome).bind(13, r.started_at).bind(14, r.ended_at).bind(15, r.strategy);
    s.bind(16, r.balance_identity).bind(17, r.balance_calibration_date);
    s.bind(18, r.software_version).bind(19, r.prev_sha256).bind(20, r.sha256);
    s.run();
    db_->exec("RELEASE append_record");
  } catch (...) {
    db_->exec("ROLLBACK TO append_record");
    db_->exec("RELEASE append_record");
    throw;
  }
  return r;
}

std::vector<DosingRecord> TrialStore::dosing_records(const RecordsFilter& filter) const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM dosing_records WHERE (?1 = '' OR ended_at "
                                      ">= ?1) AND (?2 = '' OR sample_id = ?2) ORDER BY id",
                                      kRecordColumns)
                              .c_str());
  s.bind(1, filter.since).bind(2, filter.sample_id);
  std::vector<DosingRecord> out;
  while (s.step()) out.push_back(read_record(s));
  return out;
}

RecordsVerification TrialStore::verify_records() const {
  RecordsVerification v;
  std::string prev = kGenesisSha256;
  std::int64_t expected_id = 1;
  for (const DosingRecord& r : dosing_records()) {
    ++v.records;
    auto bad = [&](std::string problem) {
      v.first_bad_id = r.id;
      v.problem = std::move(problem);
    };
    if (r.id != expected_id)
      bad(fmt::format("record {} follows record {}: a record is missing", r.id, expected_id - 1));
    else if (r.prev_sha256 != prev)
      bad(fmt::format("record {}: prev_sha256 {} is not the previous record's sha256 {}", r.id,
                      r.prev_sha256, prev));
    else if (const std::string actual = dosing_record_sha256(r); actual != r.sha256)
      bad(fmt::format("record {}: its content hashes to {}, it holds sha256 {} (edited)", r.id,
                      actual, r.sha256));
    if (!v.ok()) return v;
    prev = r.sha256;
    ++expected_id;
  }
  return v;
}

}  // namespace granular::store
