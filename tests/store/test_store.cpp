#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/scratch.hpp"
#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"

namespace gs = granular::store;
namespace fs = std::filesystem;

namespace {

fs::path temp_store(const std::string& name) {
  return granular::testing::scratch_file(name);
}

gs::TrialRecord scoop_trial(double score, double scooped) {
  gs::TrialRecord t;
  t.kind = gs::TrialKind::scoop;
  t.cell = "sim";
  t.material = "silica";
  t.started_s = 1.5;
  t.duration_s = 4.25;
  t.inputs = {{"score", score}, {"container_mg", 2000.0}};
  t.outcome = {{"scooped_mg", scooped}};
  return t;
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
    gs::TrialRecord pour;
    pour.kind = gs::TrialKind::pour;
    pour.cell = "sim";
    pour.material = "silica";
    pour.inputs = {{"angle_deg", 40.0}, {"accel_factor", 0.4}, {"inscoop_mg", 500.0}};
    pour.outcome = {{"poured_mg", 90.0}};
    store.add_trial(pour);
  }
  gs::TrialStore reopened(p);
  const auto scoops = reopened.trials(gs::TrialKind::scoop, "sim", "silica");
  ASSERT_EQ(scoops.size(), 2u);
  EXPECT_DOUBLE_EQ(scoops[0].inputs.at("score"), 3.0);
  EXPECT_DOUBLE_EQ(scoops[1].outcome.at("scooped_mg"), 120.25);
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
  gs::TrialRecord shake;
  shake.kind = gs::TrialKind::shake;
  shake.cell = "sim";
  shake.material = "silica, 70 mesh";
  shake.inputs = {{"tilt_deg", 20.0}};
  shake.outcome = {{"removed_mg", 0.4}};
  store.add_trial(shake);
  std::ostringstream out;
  store.export_trials_csv(out);
  std::istringstream lines(out.str());
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  EXPECT_EQ(header,
            "id,dispense_id,kind,cell,material,training,started_s,duration_s,in_container_mg,"
            "in_score,in_tilt_deg,out_removed_mg,out_scooped_mg");
  EXPECT_EQ(row1, "1,,scoop,sim,silica,0,1.5,4.25,2000,2.5,,,30");
  EXPECT_EQ(row2, "2,,shake,sim,\"silica, 70 mesh\",0,0,0,,,20,0.4,");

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
