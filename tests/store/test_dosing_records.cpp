// Dosing jobs and the append-only, hash-chained dosing records.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include "common/scratch.hpp"
#include "granular/store/store.hpp"
#include "sqlite3.h"

namespace gs = granular::store;
namespace fs = std::filesystem;

namespace {

gs::Job job_for(const std::string& sample, double target_mg) {
  gs::Job j;
  j.sample_id = sample;
  j.target_mg = target_mg;
  j.tolerance_mg = 1.0;
  j.target_position = 2;
  j.operator_name = "ada";
  j.lot = "L-7";
  j.strategy = "gpr";
  return j;
}

gs::DosingRecord record_for(const gs::Job& j) {
  gs::DosingRecord r;
  r.sample_id = j.sample_id;
  r.operator_name = j.operator_name;
  r.lot = j.lot;
  r.material = "silica";
  r.target_mg = j.target_mg;
  r.tolerance_mg = j.tolerance_mg;
  r.target_position = j.target_position;
  r.dispensed_mg = j.target_mg + 0.25;
  r.within_tolerance = true;
  r.strategy = j.strategy;
  r.balance_identity = "test balance SN 1";
  r.balance_calibration_date = "2026-01-02";
  r.software_version = "0.1.0";
  return r;
}

/// Queues, claims and finishes `n` jobs as done; returns the store's path.
fs::path store_with_records(const std::string& name, int n) {
  const fs::path p = granular::testing::scratch_file(name);
  gs::TrialStore store(p);
  for (int i = 0; i < n; ++i) {
    store.add_job(job_for("S" + std::to_string(i), 50.0 + i));
    gs::Job j = *store.claim_next_job();
    j.state = gs::JobState::done;
    j.dispensed_mg = j.target_mg + 0.25;
    j.within_tolerance = true;
    store.finish_job(j, record_for(j));
  }
  return p;
}

/// Runs `sql` on the file directly (as a tool other than the store would); returns SQLite's
/// error message, empty on success.
std::string raw_sql(const fs::path& p, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(p.string().c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  std::string message = rc == SQLITE_OK ? "" : (error ? error : "error");
  sqlite3_free(error);
  sqlite3_close(db);
  return message;
}

}  // namespace

TEST(DosingJobs, QueueRunsOldestFirstAndOnlyQueuedJobsCancel) {
  gs::TrialStore store(granular::testing::scratch_file("jobs.sqlite"));
  const auto a = store.add_job(job_for("A", 50));
  const auto b = store.add_job(job_for("B", 60));
  const auto c = store.add_job(job_for("C", 70));
  EXPECT_EQ(store.job(a)->state, gs::JobState::queued);
  EXPECT_FALSE(store.job(a)->created_at.empty());
  EXPECT_TRUE(store.cancel_job(b));
  EXPECT_EQ(store.job(b)->state, gs::JobState::cancelled);
  const auto first = store.claim_next_job();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->id, a);
  EXPECT_EQ(first->state, gs::JobState::running);
  EXPECT_FALSE(first->started_at.empty());
  EXPECT_FALSE(store.cancel_job(a));  // running: not cancelled
  EXPECT_EQ(store.job(a)->state, gs::JobState::running);
  EXPECT_EQ(store.claim_next_job()->id, c);  // b was cancelled
  EXPECT_FALSE(store.claim_next_job());
  EXPECT_THROW(store.cancel_job(999), std::invalid_argument);
  EXPECT_EQ(store.jobs_in(gs::JobState::running).size(), 2u);
  EXPECT_EQ(store.jobs().size(), 3u);
}

TEST(DosingJobs, FinishingAJobAppendsItsRecordInTheSameStep) {
  gs::TrialStore store(granular::testing::scratch_file("finish.sqlite"));
  store.add_job(job_for("VIAL-1", 80));
  gs::Job j = *store.claim_next_job();
  j.state = gs::JobState::done;
  j.dispensed_mg = 80.4;
  j.true_dispensed_mg = 80.3;
  j.within_tolerance = true;
  j.cell_duration_s = 31.5;
  j.dispense_id = 12;
  gs::DosingRecord rec = record_for(j);
  rec.dispensed_mg = 80.4;
  const gs::DosingRecord stored = store.finish_job(j, rec);
  EXPECT_EQ(stored.id, 1);
  EXPECT_EQ(stored.job_id, j.id);
  EXPECT_EQ(stored.outcome, "done");
  EXPECT_EQ(stored.prev_sha256, std::string(64, '0'));
  EXPECT_EQ(stored.sha256, gs::dosing_record_sha256(stored));
  const gs::Job after = *store.job(j.id);
  EXPECT_EQ(after.state, gs::JobState::done);
  EXPECT_EQ(after.record_id, stored.id);
  EXPECT_EQ(after.dispense_id, 12);
  EXPECT_DOUBLE_EQ(*after.true_dispensed_mg, 80.3);
  EXPECT_DOUBLE_EQ(after.cell_duration_s, 31.5);
  EXPECT_FALSE(after.ended_at.empty());
  // A job that is no longer running cannot be finished again (never twice).
  EXPECT_THROW(store.finish_job(after, rec), std::invalid_argument);
  EXPECT_EQ(store.dosing_records().size(), 1u);
}

TEST(DosingRecords, JsonHasTheAuditKeys) {
  const fs::path p = store_with_records("json.sqlite", 1);
  gs::TrialStore store(p);
  const auto records = store.dosing_records();
  ASSERT_EQ(records.size(), 1u);
  const auto j = nlohmann::json::parse(gs::dosing_record_json(records[0]));
  for (const char* key : {"sample_id", "operator", "lot", "material", "target_mg", "tolerance_mg",
                          "dispensed_mg", "within_tolerance", "started_at", "ended_at", "strategy",
                          "balance", "software_version", "prev_sha256", "sha256"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["operator"], "ada");
  EXPECT_EQ(j["balance"]["identity"], "test balance SN 1");
  EXPECT_EQ(j["balance"]["calibration_date"], "2026-01-02");
  EXPECT_DOUBLE_EQ(j["dispensed_mg"].get<double>(), 50.25);
  EXPECT_TRUE(std::string(j["ended_at"]).ends_with("Z"));
  EXPECT_FALSE(nlohmann::json::parse(gs::dosing_record_json(records[0], false)).contains("sha256"));
}

TEST(DosingRecords, ChainLinksEachRecordToThePreviousAndVerifies) {
  const fs::path p = store_with_records("chain.sqlite", 4);
  gs::TrialStore store(p);
  const auto records = store.dosing_records();
  ASSERT_EQ(records.size(), 4u);
  for (std::size_t i = 1; i < records.size(); ++i)
    EXPECT_EQ(records[i].prev_sha256, records[i - 1].sha256);
  const auto v = store.verify_records();
  EXPECT_TRUE(v.ok()) << v.problem;
  EXPECT_EQ(v.records, 4u);
}

TEST(DosingRecords, TriggersRefuseUpdateAndDelete) {
  const fs::path p = store_with_records("triggers.sqlite", 2);
  EXPECT_NE(raw_sql(p, "UPDATE dosing_records SET dispensed_mg=99 WHERE id=1").find("append-only"),
            std::string::npos);
  EXPECT_NE(raw_sql(p, "DELETE FROM dosing_records WHERE id=2").find("append-only"),
            std::string::npos);
  gs::TrialStore store(p);
  EXPECT_EQ(store.dosing_records().size(), 2u);
  EXPECT_DOUBLE_EQ(*store.dosing_records()[0].dispensed_mg, 50.25);
  EXPECT_TRUE(store.verify_records().ok());
}

TEST(DosingRecords, VerifyNamesTheFirstRecordEditedBehindTheTriggers) {
  const fs::path p = store_with_records("edited.sqlite", 5);
  ASSERT_EQ(raw_sql(p,
                    "DROP TRIGGER dosing_records_no_update; "
                    "UPDATE dosing_records SET dispensed_mg=60.0 WHERE id=3"),
            "");
  gs::TrialStore store(p);  // the store puts its triggers back when opened
  const auto v = store.verify_records();
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(*v.first_bad_id, 3);
  EXPECT_NE(v.problem.find("record 3"), std::string::npos);
  EXPECT_NE(raw_sql(p, "UPDATE dosing_records SET lot='x' WHERE id=1").find("append-only"),
            std::string::npos);
}

TEST(DosingRecords, VerifyFindsARecordRemovedOrARechainedHash) {
  {
    const fs::path p = store_with_records("removed.sqlite", 4);
    ASSERT_EQ(raw_sql(p,
                      "DROP TRIGGER dosing_records_no_delete; "
                      "DELETE FROM dosing_records WHERE id=2"),
              "");
    gs::TrialStore store(p);
    const auto v = store.verify_records();
    ASSERT_FALSE(v.ok());
    EXPECT_EQ(*v.first_bad_id, 3);
    EXPECT_NE(v.problem.find("missing"), std::string::npos);
  }
  {
    // Editing a record and its own hash still breaks the next record's link.
    const fs::path p = store_with_records("rehashed.sqlite", 3);
    gs::DosingRecord edited;
    {
      gs::TrialStore store(p);
      edited = store.dosing_records()[0];
    }
    edited.dispensed_mg = 70.0;
    const std::string forged = gs::dosing_record_sha256(edited);
    ASSERT_EQ(raw_sql(p,
                      "DROP TRIGGER dosing_records_no_update; UPDATE dosing_records SET "
                      "dispensed_mg=70.0, sha256='" +
                          forged + "' WHERE id=1"),
              "");
    gs::TrialStore store(p);
    const auto v = store.verify_records();
    ASSERT_FALSE(v.ok());
    EXPECT_EQ(*v.first_bad_id, 2);
    EXPECT_NE(v.problem.find("prev_sha256"), std::string::npos);
  }
}

TEST(DosingRecords, FilterBySampleAndTimeAndExportCsv) {
  const fs::path p = store_with_records("filter.sqlite", 3);
  gs::TrialStore store(p);
  EXPECT_EQ(store.dosing_records({.since = "", .sample_id = "S1"}).size(), 1u);
  EXPECT_EQ(store.dosing_records({.since = "", .sample_id = "nope"}).size(), 0u);
  EXPECT_EQ(store.dosing_records({.since = "2000-01-01", .sample_id = ""}).size(), 3u);
  EXPECT_EQ(store.dosing_records({.since = "2999-01-01T00:00:00Z", .sample_id = ""}).size(), 0u);
  std::ostringstream csv;
  store.export_records_csv(csv);
  std::istringstream lines(csv.str());
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("id,job_id,sample_id,operator,lot,material,target_mg", 0), 0u);
  EXPECT_NE(header.find("balance_identity,balance_calibration_date"), std::string::npos);
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 3);
}

TEST(DosingRecords, SchemaOneStoreIsMigratedKeepingItsDispenses) {
  const fs::path p = granular::testing::scratch_file("schema1.sqlite");
  // A store as schema 1 left it: its two tables, application id and version 1.
  ASSERT_EQ(raw_sql(p,
                    "CREATE TABLE dispenses (id INTEGER PRIMARY KEY AUTOINCREMENT, cell TEXT NOT "
                    "NULL, material TEXT NOT NULL, strategy TEXT NOT NULL, target_mg REAL NOT "
                    "NULL, tolerance_mg REAL NOT NULL, state TEXT NOT NULL, started_utc TEXT NOT "
                    "NULL, finished_utc TEXT NOT NULL DEFAULT '', case_kind TEXT NOT NULL DEFAULT "
                    "'', source_mg REAL NOT NULL DEFAULT 0, dispensed_mg REAL NOT NULL DEFAULT 0, "
                    "true_dispensed_mg REAL, error_mg REAL NOT NULL DEFAULT 0, within_tolerance "
                    "INTEGER NOT NULL DEFAULT 0, t_p_s REAL NOT NULL DEFAULT 0, t_s_s REAL NOT "
                    "NULL DEFAULT 0, t_d_s REAL NOT NULL DEFAULT 0, t_t_s REAL NOT NULL DEFAULT "
                    "0, t_o_s REAL NOT NULL DEFAULT 0, scoops INTEGER NOT NULL DEFAULT 0, "
                    "pile_strokes INTEGER NOT NULL DEFAULT 0, bulk_pours INTEGER NOT NULL DEFAULT "
                    "0, shakes INTEGER NOT NULL DEFAULT 0, message TEXT NOT NULL DEFAULT ''); "
                    "CREATE TABLE trials (id INTEGER PRIMARY KEY AUTOINCREMENT, dispense_id "
                    "INTEGER REFERENCES dispenses(id), kind TEXT NOT NULL, cell TEXT NOT NULL, "
                    "material TEXT NOT NULL, training INTEGER NOT NULL, started_s REAL NOT NULL, "
                    "duration_s REAL NOT NULL, inputs TEXT NOT NULL, outcome TEXT NOT NULL, "
                    "recorded_utc TEXT NOT NULL); "
                    "INSERT INTO dispenses (cell, material, strategy, target_mg, tolerance_mg, "
                    "state, started_utc) VALUES ('sim', 'silica', 'gpr', 42, 1, 'succeeded', "
                    "'2026-01-01T00:00:00Z'); "
                    "PRAGMA application_id=1196573006; PRAGMA user_version=1;"),
            "");
  {
    gs::TrialStore store(p);
    ASSERT_EQ(store.dispenses().size(), 1u);
    EXPECT_DOUBLE_EQ(store.dispenses()[0].target_mg, 42.0);
    store.add_job(job_for("after-migration", 30));
    EXPECT_EQ(store.jobs().size(), 1u);
    gs::ModelChoice transfer;
    transfer.transfer = true;
    store.record_model_choice("sim", "silica", transfer);  // schema 3's table
    EXPECT_TRUE(store.model_choice("sim", "silica")->transfer);
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.string().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), 3);
  sqlite3_finalize(s);
  sqlite3_close(db);
}
