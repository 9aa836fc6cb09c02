#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "common/scratch.hpp"
#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"
#include "sqlite3.h"

namespace gs = granular::store;
namespace fs = std::filesystem;

namespace {

fs::path temp_store(const std::string& name) {
  return granular::testing::scratch_file(name);
}

gs::TrialRecord scoop_trial(double score, double scooped) {
  return gs::TrialRecord{
      {.cell = "sim", .material = "silica", .started_s = 1.5, .duration_s = 4.25},
      gs::ScoopTrial{.score = score, .container_mg = 2000.0, .scooped_mg = scooped}};
}

/// Writes `trial` to a fresh store (in a dispense begun first if it has a dispense id),
/// reopens it and returns the one trial read back.
gs::TrialRecord round_trip(const std::string& name, gs::TrialRecord trial) {
  const fs::path p = temp_store(name);
  std::int64_t id = 0;
  {
    gs::TrialStore store(p);
    if (trial.dispense_id) {
      gs::DispenseRecord request;
      request.cell = trial.cell;
      request.material = trial.material;
      request.strategy = "gpr";
      request.target_mg = 50;
      trial.dispense_id = store.begin_dispense(request);
    }
    id = store.add_trial(trial);
  }
  gs::TrialStore reopened(p);
  const auto all = reopened.trials(trial.kind(), trial.cell, trial.material);
  EXPECT_EQ(all.size(), 1u);
  if (all.empty()) return {};
  EXPECT_EQ(all[0].id, id);
  EXPECT_EQ(all[0].dispense_id, trial.dispense_id);
  EXPECT_EQ(all[0].training, trial.training);
  EXPECT_EQ(all[0].started_s, trial.started_s);
  EXPECT_EQ(all[0].duration_s, trial.duration_s);
  EXPECT_EQ(all[0].kind(), trial.kind());
  return all[0];
}

/// A header in a dispense (its id set by round_trip) or in training.
gs::TrialHeader header(bool in_dispense = false) {
  return {.dispense_id = in_dispense ? std::optional<std::int64_t>(1) : std::nullopt,
          .cell = "sim",
          .material = "silica",
          .training = !in_dispense,
          .started_s = 12.125,
          .duration_s = 0.1 + 0.2};  // not exact in binary: read back bit for bit
}

/// Runs SQL on a store file directly (as an older version of the program wrote it).
void exec_sql(const fs::path& p, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.string().c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  EXPECT_EQ(rc, SQLITE_OK) << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
}

}  // namespace

TEST(TrialStore, TrialsRoundTripAndFilterByKindCellMaterial) {
  const fs::path p = temp_store("roundtrip.sqlite");
  {
    gs::TrialStore store(p);
    store.add_trial(scoop_trial(3.0, 40.5));
    store.add_trial(scoop_trial(5.0, 120.25));
    gs::TrialRecord other = scoop_trial(1.0, 8.0);
    other.material = "salt";
    store.add_trial(other);
    store.add_trial(gs::TrialRecord{
        {.cell = "sim", .material = "silica"},
        gs::PourTrial{
            .angle_deg = 40.0, .accel_factor = 0.4, .inscoop_mg = 500.0, .poured_mg = 90.0}});
  }
  gs::TrialStore reopened(p);
  const auto scoops = reopened.trials(gs::TrialKind::scoop, "sim", "silica");
  ASSERT_EQ(scoops.size(), 2u);
  EXPECT_DOUBLE_EQ(scoops[0].get<gs::ScoopTrial>().score, 3.0);
  EXPECT_DOUBLE_EQ(scoops[1].get<gs::ScoopTrial>().scooped_mg, 120.25);
  EXPECT_DOUBLE_EQ(scoops[1].duration_s, 4.25);
  EXPECT_FALSE(scoops[0].dispense_id.has_value());
  EXPECT_EQ(reopened.trial_count(gs::TrialKind::scoop, "sim", "salt"), 1u);
  EXPECT_EQ(reopened.trial_count(gs::TrialKind::pour, "sim", "silica"), 1u);
  EXPECT_EQ(reopened.all_trials().size(), 4u);
}

TEST(TrialStore, RejectsNonFiniteValues) {
  gs::TrialStore store(temp_store("nan.sqlite"));
  gs::TrialRecord t = scoop_trial(std::nan(""), 1.0);
  EXPECT_THROW(store.add_trial(t), std::invalid_argument);
  EXPECT_EQ(store.all_trials().size(), 0u);
}

TEST(TrialStore, UnfinishedDispenseIsVisibleAfterReopenUntilFinishedOrRecovered) {
  const fs::path p = temp_store("dispense.sqlite");
  std::int64_t a = 0, b = 0;
  {
    gs::TrialStore store(p);
    gs::DispenseRecord req;
    req.cell = "sim";
    req.material = "silica";
    req.strategy = "gpr";
    req.target_mg = 50.0;
    req.source_mg = 2000.0;
    a = store.begin_dispense(req);
    b = store.begin_dispense(req);
    gs::TrialRecord t = scoop_trial(4.0, 60.0);
    t.dispense_id = a;
    store.add_trial(t);
  }
  gs::TrialStore store(p);
  auto unfinished = store.unfinished_dispenses();
  ASSERT_EQ(unfinished.size(), 2u);
  EXPECT_EQ(unfinished[0].id, a);
  EXPECT_DOUBLE_EQ(unfinished[0].target_mg, 50.0);
  EXPECT_EQ(store.all_trials().at(0).dispense_id, a);

  gs::DispenseRecord done = unfinished[1];
  done.state = gs::DispenseState::succeeded;
  done.dispensed_mg = 50.3;
  done.true_dispensed_mg = 50.28;
  done.error_mg = 0.3;
  done.within_tolerance = true;
  done.t_o_s = 42.0;
  done.shakes = 7;
  store.finish_dispense(done);
  store.mark_recovered(a, "emptied scoop into source, re-tared");
  EXPECT_TRUE(store.unfinished_dispenses().empty());
  const auto finished = store.dispense(b);
  ASSERT_TRUE(finished.has_value());
  EXPECT_EQ(finished->state, gs::DispenseState::succeeded);
  EXPECT_DOUBLE_EQ(*finished->true_dispensed_mg, 50.28);
  EXPECT_EQ(finished->shakes, 7);
  EXPECT_FALSE(finished->finished_utc.empty());
  EXPECT_EQ(store.dispense(a)->state, gs::DispenseState::recovered);
  EXPECT_THROW(store.mark_recovered(999, "x"), std::invalid_argument);
}

TEST(TrialStore, RefusesAFileThatIsNotAStore) {
  const fs::path p = temp_store("garbage.sqlite");
  {
    std::ofstream f(p);
    f << "this is not a database, just text that is long enough to look like a header......";
  }
  EXPECT_THROW(gs::TrialStore{p}, granular::UsageError);
}

TEST(TrialStore, DetectsCorruptionOnOpen) {
  const fs::path p = temp_store("corrupt.sqlite");
  {
    gs::TrialStore store(p);
    for (int i = 0; i < 400; ++i) store.add_trial(scoop_trial(i * 0.01, i * 0.5));
  }
  // Checkpointed on close; overwrite bytes in the middle of the table's pages.
  const auto size = fs::file_size(p);
  ASSERT_GT(size, 8192u);
  {
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    std::string junk(1500, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  bool refused = false;
  try {
    gs::TrialStore store(p);
    (void)store.all_trials();
  } catch (const granular::CellFault& e) {
    refused = std::string(e.what()).find("integrity") != std::string::npos;
  } catch (const std::exception&) {
    refused = true;
  }
  EXPECT_TRUE(refused);
}

TEST(TrialStore, ExportsCsvWithOneColumnPerNamedValue) {
  gs::TrialStore store(temp_store("csv.sqlite"));
  store.add_trial(scoop_trial(2.5, 30.0));
  store.add_trial(gs::TrialRecord{
      {.cell = "sim", .material = "silica, 70 mesh"},
      gs::ShakeTrial{
          .tilt_deg = 20.0, .duty = 0.5, .duration_ms = 250, .inscoop_mg = 61, .removed_mg = 0.4}});
  std::ostringstream out;
  store.export_trials_csv(out);
  std::istringstream lines(out.str());
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  EXPECT_EQ(header,
            "id,dispense_id,kind,cell,material,training,started_s,duration_s,in_container_mg,"
            "in_duration_ms,in_duty,in_inscoop_before_mg,in_inscoop_mg,in_score,in_tilt_deg,"
            "out_removed_mg,out_scooped_mg");
  EXPECT_EQ(row1, "1,,scoop,sim,silica,0,1.5,4.25,2000,,,0,,2.5,,,30");
  EXPECT_EQ(row2, "2,,shake,sim,\"silica, 70 mesh\",0,0,0,,250,0.5,,61,,20,0.4,");

  gs::DispenseRecord req;
  req.cell = "sim";
  req.material = "silica";
  req.strategy = "baseline";
  req.target_mg = 20;
  store.begin_dispense(req);
  std::ostringstream d;
  store.export_dispenses_csv(d);
  EXPECT_NE(d.str().find(",baseline,20,1,running,"), std::string::npos) << d.str();
}

// One round trip per trial kind: every typed field is written to the columns and read back
// bit for bit (operator== compares every field exactly), with the header.
TEST(TrialStore, ScoopTrialRoundTrips) {
  const gs::TrialRecord in{header(true), gs::ScoopTrial{.score = 2.0 / 3.0,
                                                        .container_mg = 2086.0,
                                                        .inscoop_before_mg = 41.7,
                                                        .scooped_mg = 12.345678901234567}};
  const gs::TrialRecord out = round_trip("rt-scoop.sqlite", in);
  ASSERT_NE(out.get_if<gs::ScoopTrial>(), nullptr);
  EXPECT_TRUE(out.data == in.data);
  EXPECT_FALSE(gs::is_scoop_into_empty(out));
}

// The seen inputs round-trip; a scoop trial stored without them (every trial of a store
// from before they were recorded) reads back with none.
TEST(TrialStore, ScoopTrialSeenInputsRoundTripAndMayBeAbsent) {
  const gs::TrialRecord in{header(true), gs::ScoopTrial{.score = 5.5,
                                                        .container_mg = 1200.0,
                                                        .swept_mg = 321.25,
                                                        .lip_height_mm = 1.5,
                                                        .path_in_material_mm = 12.0,
                                                        .scooped_mg = 80.0}};
  const gs::TrialRecord out = round_trip("rt-scoop-seen.sqlite", in);
  ASSERT_NE(out.get_if<gs::ScoopTrial>(), nullptr);
  EXPECT_TRUE(out.data == in.data);
  EXPECT_EQ(out.get<gs::ScoopTrial>().swept_mg, 321.25);
  const gs::TrialRecord old{
      header(true), gs::ScoopTrial{.score = 5.5, .container_mg = 1200.0, .scooped_mg = 80.0}};
  const gs::ScoopTrial back = round_trip("rt-scoop-old.sqlite", old).get<gs::ScoopTrial>();
  EXPECT_FALSE(back.swept_mg.has_value());
  EXPECT_FALSE(back.lip_height_mm.has_value());
  EXPECT_FALSE(back.path_in_material_mm.has_value());
}

TEST(TrialStore, StrokeTrialRoundTrips) {
  const gs::TrialRecord in{
      header(),
      gs::StrokeTrial{.score_before = 1.0 / 7.0, .container_mg = 1500.5, .score_after = 2.25}};
  const gs::TrialRecord out = round_trip("rt-stroke.sqlite", in);
  ASSERT_NE(out.get_if<gs::StrokeTrial>(), nullptr);
  EXPECT_TRUE(out.data == in.data);
  EXPECT_EQ(out.get_if<gs::ScoopTrial>(), nullptr);
}

TEST(TrialStore, PourTrialRoundTripsWithAndWithoutAPrediction) {
  const gs::TrialRecord in{header(true), gs::PourTrial{.angle_deg = 47.25,
                                                       .accel_factor = 0.1 * 3,
                                                       .inscoop_mg = 512.0,
                                                       .predicted_mg = 93.4,
                                                       .poured_mg = 98.5}};
  const gs::TrialRecord out = round_trip("rt-pour.sqlite", in);
  ASSERT_NE(out.get_if<gs::PourTrial>(), nullptr);
  EXPECT_TRUE(out.data == in.data);
  EXPECT_EQ(out.get<gs::PourTrial>().predicted_mg, std::optional<double>(93.4));

  gs::TrialRecord training{
      header(),
      gs::PourTrial{.angle_deg = 60, .accel_factor = 0.8, .inscoop_mg = 300, .poured_mg = 42}};
  const gs::TrialRecord back = round_trip("rt-pour-training.sqlite", training);
  ASSERT_NE(back.get_if<gs::PourTrial>(), nullptr);
  EXPECT_TRUE(back.data == training.data);
  EXPECT_FALSE(back.get<gs::PourTrial>().predicted_mg.has_value());
}

TEST(TrialStore, ShakeTrialRoundTrips) {
  const gs::TrialRecord in{header(true), gs::ShakeTrial{.tilt_deg = 23.5,
                                                        .duty = 0.65,
                                                        .duration_ms = 400.0,
                                                        .inscoop_mg = 61.25,
                                                        .removed_mg = -0.0125}};
  const gs::TrialRecord out = round_trip("rt-shake.sqlite", in);
  ASSERT_NE(out.get_if<gs::ShakeTrial>(), nullptr);
  EXPECT_TRUE(out.data == in.data);
}

// A store written before the typed records (the same schema 1 columns, JSON objects of named
// values; an early scoop without inscoop_before_mg, a training pour without predicted_mg)
// still loads; a row lacking a value of its kind is refused by name, not read as 0.
TEST(TrialStore, LoadsRowsWrittenInTheColumnLayoutAndNamesAMissingValue) {
  const fs::path p = temp_store("legacy.sqlite");
  { gs::TrialStore create(p); }
  exec_sql(p,
           "INSERT INTO trials (dispense_id, kind, cell, material, training, started_s, "
           "duration_s, inputs, outcome, recorded_utc) VALUES "
           "(NULL, 'scoop', 'sim', 'silica', 1, 1, 2, '{\"container_mg\":2000.0,\"score\":3.5}', "
           "'{\"scooped_mg\":40.5}', '2026-01-01T00:00:00Z'),"
           "(NULL, 'pour', 'sim', 'silica', 1, 3, 4, "
           "'{\"accel_factor\":0.4,\"angle_deg\":45.0,\"inscoop_mg\":300.0}', "
           "'{\"poured_mg\":80.0}', '2026-01-01T00:00:00Z')");
  {
    gs::TrialStore store(p);
    const auto scoops = store.trials(gs::TrialKind::scoop, "sim", "silica");
    ASSERT_EQ(scoops.size(), 1u);
    EXPECT_EQ(scoops[0].get<gs::ScoopTrial>().score, 3.5);
    EXPECT_EQ(scoops[0].get<gs::ScoopTrial>().inscoop_before_mg, 0.0);
    EXPECT_TRUE(gs::is_scoop_into_empty(scoops[0]));
    const auto pours = store.trials(gs::TrialKind::pour, "sim", "silica");
    ASSERT_EQ(pours.size(), 1u);
    EXPECT_EQ(pours[0].get<gs::PourTrial>().angle_deg, 45.0);
    EXPECT_FALSE(pours[0].get<gs::PourTrial>().predicted_mg.has_value());
    // What the program writes for such a trial today is the same text.
    store.add_trial(gs::TrialRecord{
        {.cell = "sim", .material = "silica", .training = true, .started_s = 3, .duration_s = 4},
        pours[0].data});
  }
  exec_sql(p,
           "CREATE TABLE same AS SELECT count(DISTINCT inputs || outcome) AS n FROM trials "
           "WHERE kind = 'pour'");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(p.string().c_str(), &db), SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT n FROM same", -1, &s, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(s, 0), 1);
    sqlite3_finalize(s);
    sqlite3_exec(db, "DROP TABLE same", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  exec_sql(p,
           "INSERT INTO trials (dispense_id, kind, cell, material, training, started_s, "
           "duration_s, inputs, outcome, recorded_utc) VALUES "
           "(NULL, 'shake', 'sim', 'silica', 0, 5, 6, '{\"tilt_deg\":20.0}', "
           "'{\"removed_mg\":0.4}', '2026-01-01T00:00:00Z')");
  gs::TrialStore store(p);
  try {
    (void)store.trials(gs::TrialKind::shake, "sim", "silica");
    ADD_FAILURE() << "a shake without duty was read";
  } catch (const granular::CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("inputs.duty"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("trial 4"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.trials(gs::TrialKind::scoop, "sim", "silica").size(), 1u);
}

TEST(TrialStore, AModelChoiceIsKeptPerCellAndMaterialReplacedAndSurvivesReopening) {
  const fs::path p = temp_store("model-choice.sqlite");
  fs::remove(p);
  {
    gs::TrialStore store(p);
    EXPECT_FALSE(store.model_choice("cell", "sand").has_value()) << "none recorded: plain fit";
    gs::ModelChoice transfer;
    transfer.transfer = true;
    transfer.transferred_from = "salt (40 trials)";
    store.record_model_choice("cell", "sand", transfer);
    store.record_model_choice("cell", "salt", gs::ModelChoice{});
  }
  gs::TrialStore store(p);
  const auto sand = store.model_choice("cell", "sand");
  ASSERT_TRUE(sand.has_value());
  EXPECT_TRUE(sand->transfer);
  EXPECT_EQ(sand->transferred_from, "salt (40 trials)");
  EXPECT_FALSE(sand->recorded_utc.empty());
  ASSERT_TRUE(store.model_choice("cell", "salt").has_value());
  EXPECT_FALSE(store.model_choice("cell", "salt")->transfer);
  EXPECT_FALSE(store.model_choice("other-cell", "sand").has_value());
  // The last choice replaces the earlier one.
  store.record_model_choice("cell", "sand", gs::ModelChoice{});
  EXPECT_FALSE(store.model_choice("cell", "sand")->transfer);
  EXPECT_EQ(store.model_choice("cell", "sand")->transferred_from, "");
}
