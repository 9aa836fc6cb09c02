#include "granular/store/store.hpp"

#include <fmt/format.h>

#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "granular/common/errors.hpp"
#include "sha256_hex.hpp"
#include "sqlite_handle.hpp"
#include "trial_columns.hpp"
#include "utc_time.hpp"

namespace granular::store {

using detail::utc_now_iso;

namespace {

// Schema 2 added the dosing jobs and records, schema 3 the model choices; an older store is
// migrated when opened (the new tables are created, nothing of the old ones changes).
constexpr int kSchemaVersion = 3;
constexpr int kOldestMigratedSchema = 1;
constexpr std::int64_t kApplicationId = 0x4752414E;  // "GRAN"

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS dispenses (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  cell TEXT NOT NULL, material TEXT NOT NULL, strategy TEXT NOT NULL,
  target_mg REAL NOT NULL, tolerance_mg REAL NOT NULL,
  state TEXT NOT NULL, started_utc TEXT NOT NULL, finished_utc TEXT NOT NULL DEFAULT '',
  case_kind TEXT NOT NULL DEFAULT '', source_mg REAL NOT NULL DEFAULT 0,
  dispensed_mg REAL NOT NULL DEFAULT 0, true_dispensed_mg REAL,
  error_mg REAL NOT NULL DEFAULT 0, within_tolerance INTEGER NOT NULL DEFAULT 0,
  t_p_s REAL NOT NULL DEFAULT 0, t_s_s REAL NOT NULL DEFAULT 0, t_d_s REAL NOT NULL DEFAULT 0,
  t_t_s REAL NOT NULL DEFAULT 0, t_o_s REAL NOT NULL DEFAULT 0,
  scoops INTEGER NOT NULL DEFAULT 0, pile_strokes INTEGER NOT NULL DEFAULT 0,
  bulk_pours INTEGER NOT NULL DEFAULT 0, shakes INTEGER NOT NULL DEFAULT 0,
  message TEXT NOT NULL DEFAULT '');
CREATE TABLE IF NOT EXISTS trials (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  dispense_id INTEGER REFERENCES dispenses(id),
  kind TEXT NOT NULL, cell TEXT NOT NULL, material TEXT NOT NULL,
  training INTEGER NOT NULL, started_s REAL NOT NULL, duration_s REAL NOT NULL,
  inputs TEXT NOT NULL, outcome TEXT NOT NULL, recorded_utc TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS trials_by_kind ON trials(kind, cell, material);
CREATE TABLE IF NOT EXISTS jobs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  sample_id TEXT NOT NULL, target_mg REAL NOT NULL, tolerance_mg REAL NOT NULL,
  target_position INTEGER NOT NULL, operator TEXT NOT NULL, lot TEXT NOT NULL,
  strategy TEXT NOT NULL, state TEXT NOT NULL, created_at TEXT NOT NULL,
  started_at TEXT NOT NULL DEFAULT '', ended_at TEXT NOT NULL DEFAULT '',
  dispense_id INTEGER, record_id INTEGER, dispensed_mg REAL, true_dispensed_mg REAL,
  within_tolerance INTEGER NOT NULL DEFAULT 0, cell_duration_s REAL NOT NULL DEFAULT 0,
  message TEXT NOT NULL DEFAULT '');
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs(state, id);
CREATE TABLE IF NOT EXISTS dosing_records (
  id INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL, sample_id TEXT NOT NULL, operator TEXT NOT NULL, lot TEXT NOT NULL,
  material TEXT NOT NULL, target_mg REAL NOT NULL, tolerance_mg REAL NOT NULL,
  target_position INTEGER NOT NULL, dispensed_mg REAL, within_tolerance INTEGER NOT NULL,
  outcome TEXT NOT NULL, started_at TEXT NOT NULL, ended_at TEXT NOT NULL,
  strategy TEXT NOT NULL, balance_identity TEXT NOT NULL,
  balance_calibration_date TEXT NOT NULL, software_version TEXT NOT NULL,
  prev_sha256 TEXT NOT NULL, sha256 TEXT NOT NULL);
CREATE TRIGGER IF NOT EXISTS dosing_records_no_update BEFORE UPDATE ON dosing_records
  BEGIN SELECT RAISE(ABORT, 'dosing records are append-only: UPDATE refused'); END;
CREATE TRIGGER IF NOT EXISTS dosing_records_no_delete BEFORE DELETE ON dosing_records
  BEGIN SELECT RAISE(ABORT, 'dosing records are append-only: DELETE refused'); END;
CREATE TABLE IF NOT EXISTS model_choices (
  cell TEXT NOT NULL, material TEXT NOT NULL, transfer INTEGER NOT NULL,
  transferred_from TEXT NOT NULL, recorded_utc TEXT NOT NULL,
  PRIMARY KEY (cell, material));
)sql";

constexpr const char* kDispenseColumns =
    "id, cell, material, strategy, target_mg, tolerance_mg, state, started_utc, finished_utc, "
    "case_kind, source_mg, dispensed_mg, true_dispensed_mg, error_mg, within_tolerance, "
    "t_p_s, t_s_s, t_d_s, t_t_s, t_o_s, scoops, pile_strokes, bulk_pours, shakes, message";

constexpr const char* kTrialColumns =
    "id, dispense_id, kind, cell, material, training, started_s, duration_s, inputs, outcome";

DispenseRecord read_dispense(const Statement& s) {
  DispenseRecord r;
  r.id = s.column_int(0);
  r.cell = s.column_text(1);
  r.material = s.column_text(2);
  r.strategy = s.column_text(3);
  r.target_mg = s.column_double(4);
  r.tolerance_mg = s.column_double(5);
  r.state = dispense_state_from_string(s.column_text(6));
  r.started_utc = s.column_text(7);
  r.finished_utc = s.column_text(8);
  r.case_kind = s.column_text(9);
  r.source_mg = s.column_double(10);
  r.dispensed_mg = s.column_double(11);
  if (!s.column_is_null(12)) r.true_dispensed_mg = s.column_double(12);
  r.error_mg = s.column_double(13);
  r.within_tolerance = s.column_int(14) != 0;
  r.t_p_s = s.column_double(15);
  r.t_s_s = s.column_double(16);
  r.t_d_s = s.column_double(17);
  r.t_t_s = s.column_double(18);
  r.t_o_s = s.column_double(19);
  r.scoops = static_cast<int>(s.column_int(20));
  r.pile_strokes = static_cast<int>(s.column_int(21));
  r.bulk_pours = static_cast<int>(s.column_int(22));
  r.shakes = static_cast<int>(s.column_int(23));
  r.message = s.column_text(24);
  return r;
}

TrialRecord read_trial(const Statement& s) {
  TrialRecord t;
  t.id = s.column_int(0);
  if (!s.column_is_null(1)) t.dispense_id = s.column_int(1);
  const TrialKind kind = trial_kind_from_string(s.column_text(2));
  t.cell = s.column_text(3);
  t.material = s.column_text(4);
  t.training = s.column_int(5) != 0;
  t.started_s = s.column_double(6);
  t.duration_s = s.column_double(7);
  try {
    t.data = detail::trial_data_from_columns(kind, s.column_text(8), s.column_text(9));
  } catch (const std::exception& e) {
    throw CellFault(fmt::format("trial {} in the store cannot be read: {}", t.id, e.what()));
  }
  return t;
}

}  // namespace

const char* to_string(TrialKind kind) {
  switch (kind) {
    case TrialKind::scoop:
      return "scoop";
    case TrialKind::stroke:
      return "stroke";
    case TrialKind::pour:
      return "pour";
    case TrialKind::shake:
      return "shake";
  }
  return "?";
}

TrialKind trial_kind_from_string(const std::string& name) {
  for (TrialKind k : {TrialKind::scoop, TrialKind::stroke, TrialKind::pour, TrialKind::shake})
    if (name == to_string(k)) return k;
  throw std::invalid_argument("unknown trial kind: " + name);
}

const char* to_string(DispenseState state) {
  switch (state) {
    case DispenseState::running:
      return "running";
    case DispenseState::succeeded:
      return "succeeded";
    case DispenseState::failed:
      return "failed";
    case DispenseState::recovered:
      return "recovered";
    case DispenseState::aborted:
      return "aborted";
  }
  return "?";
}

DispenseState dispense_state_from_string(const std::string& name) {
  for (DispenseState s : {DispenseState::running, DispenseState::succeeded, DispenseState::failed,
                          DispenseState::recovered, DispenseState::aborted})
    if (name == to_string(s)) return s;
  throw std::invalid_argument("unknown dispense state: " + name);
}

TrialStore::TrialStore(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  try {
    db_ = std::make_unique<SqliteHandle>(path.string());
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("store {}: {}", path.string(), e.what()));
  }
  std::int64_t version = 0, application = 0;
  try {
    Statement v(db_->get(), "PRAGMA user_version");
    if (v.step()) version = v.column_int(0);
    Statement a(db_->get(), "PRAGMA application_id");
    if (a.step()) application = a.column_int(0);
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("store {} is not a granular store: {}", path.string(), e.what()));
  }
  if (version == 0 && application == 0) {
    Statement tables(db_->get(), "SELECT count(*) FROM sqlite_master");
    tables.step();
    if (tables.column_int(0) != 0)
      throw UsageError(fmt::format("store {} is a SQLite file of another program", path.string()));
  } else if (application != kApplicationId || version < kOldestMigratedSchema ||
             version > kSchemaVersion) {
    throw UsageError(
        fmt::format("store {} has application id {:#x} schema {}, expected {:#x} schema {}",
                    path.string(), application, version, kApplicationId, kSchemaVersion));
  }
  try {
    db_->exec("PRAGMA journal_mode=WAL");
    db_->exec("PRAGMA synchronous=FULL");
    db_->exec("PRAGMA foreign_keys=ON");
    std::string findings;
    try {
      Statement check(db_->get(), "PRAGMA integrity_check");
      while (check.step()) {
        const std::string line = check.column_text(0);
        if (line != "ok") findings += (findings.empty() ? "" : "; ") + line;
      }
    } catch (const std::exception& e) {  // so damaged that the check itself stopped
      findings = e.what();
    }
    if (!findings.empty())
      throw CellFault(
          fmt::format("store {} failed its integrity check: {}", path.string(), findings));
    db_->exec("BEGIN IMMEDIATE");
    db_->exec(kSchema);
    db_->exec(fmt::format("PRAGMA application_id={}; PRAGMA user_version={}", kApplicationId,
                          kSchemaVersion));
    db_->exec("COMMIT");
  } catch (const CellFault&) {
    throw;
  } catch (const std::exception& e) {
    throw CellFault(fmt::format("store {}: {}", path.string(), e.what()));
  }
}

TrialStore::~TrialStore() = default;
TrialStore::TrialStore(TrialStore&&) noexcept = default;
TrialStore& TrialStore::operator=(TrialStore&&) noexcept = default;

std::int64_t TrialStore::begin_dispense(const DispenseRecord& request) {
  Statement s(db_->get(),
              "INSERT INTO dispenses (cell, material, strategy, target_mg, tolerance_mg, state, "
              "started_utc, source_mg) VALUES (?, ?, ?, ?, ?, 'running', ?, ?)");
  s.bind(1, request.cell).bind(2, request.material).bind(3, request.strategy);
  s.bind(4, request.target_mg).bind(5, request.tolerance_mg).bind(6, utc_now_iso());
  s.bind(7, request.source_mg);
  s.run();
  return db_->last_insert_id();
}

void TrialStore::finish_dispense(const DispenseRecord& r) {
  Statement s(db_->get(),
              "UPDATE dispenses SET state=?, finished_utc=?, case_kind=?, source_mg=?, "
              "dispensed_mg=?, true_dispensed_mg=?, error_mg=?, within_tolerance=?, t_p_s=?, "
              "t_s_s=?, t_d_s=?, t_t_s=?, t_o_s=?, scoops=?, pile_strokes=?, bulk_pours=?, "
              "shakes=?, message=? WHERE id=?");
  s.bind(1, std::string(to_string(r.state))).bind(2, utc_now_iso()).bind(3, r.case_kind);
  s.bind(4, r.source_mg).bind(5, r.dispensed_mg).bind(6, r.true_dispensed_mg).bind(7, r.error_mg);
  s.bind(8, r.within_tolerance ? 1 : 0).bind(9, r.t_p_s).bind(10, r.t_s_s).bind(11, r.t_d_s);
  s.bind(12, r.t_t_s).bind(13, r.t_o_s).bind(14, r.scoops).bind(15, r.pile_strokes);
  s.bind(16, r.bulk_pours).bind(17, r.shakes).bind(18, r.message).bind(19, r.id);
  s.run();
  if (db_->changes() != 1) throw std::invalid_argument(fmt::format("no dispense with id {}", r.id));
}

void TrialStore::mark_recovered(std::int64_t dispense_id, const std::string& message) {
  Statement s(db_->get(),
              "UPDATE dispenses SET state='recovered', finished_utc=?, message=? WHERE id=?");
  s.bind(1, utc_now_iso()).bind(2, message).bind(3, dispense_id);
  s.run();
  if (db_->changes() != 1)
    throw std::invalid_argument(fmt::format("no dispense with id {}", dispense_id));
}

std::vector<DispenseRecord> TrialStore::unfinished_dispenses() const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM dispenses WHERE state='running' ORDER BY id",
                                      kDispenseColumns)
                              .c_str());
  std::vector<DispenseRecord> out;
  while (s.step()) out.push_back(read_dispense(s));
  return out;
}

std::vector<DispenseRecord> TrialStore::dispenses() const {
  Statement s(db_->get(),
              fmt::format("SELECT {} FROM dispenses ORDER BY id", kDispenseColumns).c_str());
  std::vector<DispenseRecord> out;
  while (s.step()) out.push_back(read_dispense(s));
  return out;
}

std::optional<DispenseRecord> TrialStore::dispense(std::int64_t id) const {
  Statement s(db_->get(),
              fmt::format("SELECT {} FROM dispenses WHERE id=?", kDispenseColumns).c_str());
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_dispense(s);
}

std::int64_t TrialStore::add_trial(const TrialRecord& t) {
  if (!std::isfinite(t.started_s) || !std::isfinite(t.duration_s))
    throw std::invalid_argument("trial time is not finite");
  const detail::NamedValues values = detail::named_values(t.data);
  const std::string inputs = detail::column_text(values.inputs);
  const std::string outcome = detail::column_text(values.outcome);
  Statement s(db_->get(),
              "INSERT INTO trials (dispense_id, kind, cell, material, training, started_s, "
              "duration_s, inputs, outcome, recorded_utc) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (t.dispense_id)
    s.bind(1, *t.dispense_id);
  else
    s.bind_null(1);
  s.bind(2, std::string(to_string(t.kind()))).bind(3, t.cell).bind(4, t.material);
  s.bind(5, t.training ? 1 : 0).bind(6, t.started_s).bind(7, t.duration_s).bind(8, inputs);
  s.bind(9, outcome).bind(10, utc_now_iso());
  s.run();
  return db_->last_insert_id();
}

std::vector<TrialRecord> TrialStore::trials(TrialKind kind, const std::string& cell,
                                            const std::string& material) const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM trials WHERE kind=? AND cell=? AND "
                                      "material=? ORDER BY id",
                                      kTrialColumns)
                              .c_str());
  s.bind(1, std::string(to_string(kind))).bind(2, cell).bind(3, material);
  std::vector<TrialRecord> out;
  while (s.step()) out.push_back(read_trial(s));
  return out;
}

std::vector<TrialRecord> TrialStore::all_trials() const {
  Statement s(db_->get(), fmt::format("SELECT {} FROM trials ORDER BY id", kTrialColumns).c_str());
  std::vector<TrialRecord> out;
  while (s.step()) out.push_back(read_trial(s));
  return out;
}

std::size_t TrialStore::trial_count(TrialKind kind, const std::string& cell,
                                    const std::string& material) const {
  Statement s(db_->get(), "SELECT count(*) FROM trials WHERE kind=? AND cell=? AND material=?");
  s.bind(1, std::string(to_string(kind))).bind(2, cell).bind(3, material);
  s.step();
  return static_cast<std::size_t>(s.column_int(0));
}

void TrialStore::record_model_choice(const std::string& cell, const std::string& material,
                                     const ModelChoice& choice) {
  Statement s(db_->get(),
              "INSERT OR REPLACE INTO model_choices (cell, material, transfer, transferred_from, "
              "recorded_utc) VALUES (?, ?, ?, ?, ?)");
  s.bind(1, cell)
      .bind(2, material)
      .bind(3, static_cast<std::int64_t>(choice.transfer ? 1 : 0))
      .bind(4, choice.transferred_from)
      .bind(5, utc_now_iso());
  s.step();
}

std::optional<ModelChoice> TrialStore::model_choice(const std::string& cell,
                                                    const std::string& material) const {
  Statement s(db_->get(),
              "SELECT transfer, transferred_from, recorded_utc FROM model_choices WHERE cell=? "
              "AND material=?");
  s.bind(1, cell).bind(2, material);
  if (!s.step()) return std::nullopt;
  ModelChoice c;
  c.transfer = s.column_int(0) != 0;
  c.transferred_from = s.column_text(1);
  c.recorded_utc = s.column_text(2);
  return c;
}

std::filesystem::path default_store_path() {
  if (const char* env = std::getenv("GRANULAR_STORE"); env && *env) return env;
  if (const char* xdg = std::getenv("XDG_DATA_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "granular" / "store.sqlite";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".local" / "share" / "granular" / "store.sqlite";
  return "granular-store.sqlite";
}

}  // namespace granular::store

namespace granular::store {

void TrialStore::copy_to(const std::filesystem::path& destination) const {
  std::error_code ec;
  if (std::filesystem::exists(destination, ec))
    throw UsageError(
        fmt::format("cannot copy the store to {}: the file exists", destination.string()));
  if (destination.has_parent_path())
    std::filesystem::create_directories(destination.parent_path(), ec);
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db_->get(), "VACUUM INTO ?1", -1, &raw, nullptr) != SQLITE_OK)
    throw CellFault(fmt::format("store {}: {}", path_.string(), sqlite3_errmsg(db_->get())));
  std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> stmt(raw, sqlite3_finalize);
  const std::string target = destination.string();
  sqlite3_bind_text(stmt.get(), 1, target.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(stmt.get()) != SQLITE_DONE)
    throw CellFault(fmt::format("copying store {} to {}: {}", path_.string(), target,
                                sqlite3_errmsg(db_->get())));
}

std::string TrialStore::trials_sha256() const {
  std::ostringstream csv;
  export_trials_csv(csv);
  return detail::sha256_hex(csv.str());
}

}  // namespace granular::store
