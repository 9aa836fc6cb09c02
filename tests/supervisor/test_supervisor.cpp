// The dispensing method on a fake cell: results, refusals, recovery, the store's record.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/fake_cell.hpp"
#include "common/scratch.hpp"
#include "granular/common/errors.hpp"
#include "granular/supervisor/supervisor.hpp"

namespace gsv = granular::supervisor;
namespace gs = granular::store;
namespace fs = std::filesystem;

namespace {

fs::path fresh_store(const std::string& name) {
  return granular::testing::scratch_file(name);
}

struct Rig {
  Rig(double source_mg, double score, unsigned seed, const std::string& store_name)
      : cell(clock, source_mg, score, seed), store(fresh_store(store_name)) {}
  gsv::CellPorts ports(bool truth = true) {
    gsv::CellPorts p = cell.ports();
    p.scoop_model = &scoop_model;
    p.pour_model = &pour_model;
    if (!truth) p.truth = nullptr;
    return p;
  }
  granular::VirtualClock clock;
  fake::FakeCell cell;
  fake::FakeScoopModel scoop_model;
  fake::FakePourModel pour_model;
  gs::TrialStore store;
};

}  // namespace

TEST(Supervisor, EdgeCaseDispenseIsWithinToleranceAndRecordsEverything) {
  Rig rig(1500, 0.5, 7, "edge.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const gsv::DispenseResult r = sv.dispense({60.0, gsv::Strategy::gpr});
  EXPECT_EQ(r.dispense_case, gsv::DispenseCase::edge);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(r.dispensed_mg, 60.0, 1.0);
  EXPECT_NEAR(rig.cell.in_target_mg(), 60.0, 1.0);
  EXPECT_GE(r.scoops, 1);
  EXPECT_GE(r.pile_strokes, 1);  // score 0.5 at 1500 mg scoops ~6 mg: a pile is quicker
  EXPECT_NEAR(r.t_o_s, r.t_p_s + r.t_s_s + r.t_d_s, 1e-9);
  EXPECT_GT(r.t_p_s, 0);
  EXPECT_GT(r.t_s_s, 0);
  EXPECT_GT(r.t_t_s, 0);
  // All clock time of the dispense falls in a phase.
  EXPECT_NEAR(r.t_o_s + r.t_t_s, rig.clock.now_s() - 1.5, 1e-6);  // minus the first reading

  const auto trials = rig.store.all_trials();
  int scoops = 0, scoops_into_empty = 0, strokes = 0, pours = 0, shakes = 0;
  for (const auto& t : trials) {
    EXPECT_EQ(t.dispense_id, r.dispense_id);
    EXPECT_GT(t.duration_s, 0);
    scoops += t.kind() == gs::TrialKind::scoop;
    scoops_into_empty += gs::is_scoop_into_empty(t);
    strokes += t.kind() == gs::TrialKind::stroke;
    pours += t.kind() == gs::TrialKind::pour;
    shakes += t.kind() == gs::TrialKind::shake;
  }
  EXPECT_EQ(scoops, r.scoops);
  EXPECT_EQ(strokes, r.pile_strokes);
  EXPECT_EQ(pours, r.bulk_pours);
  EXPECT_EQ(shakes, r.shakes);
  const auto stored = rig.store.dispense(r.dispense_id);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->state, gs::DispenseState::succeeded);
  EXPECT_DOUBLE_EQ(stored->dispensed_mg, r.dispensed_mg);
  EXPECT_DOUBLE_EQ(stored->t_o_s, r.t_o_s);
  EXPECT_EQ(stored->case_kind, "edge");
  // Online update: the models took this dispense's scoops and pours.
  EXPECT_EQ(rig.scoop_model.added, scoops_into_empty);
  EXPECT_GE(scoops_into_empty, 1);
  EXPECT_EQ(rig.pour_model.added, r.bulk_pours);
}

TEST(Supervisor, PileStopsWhenThePredictedScoopBringsWhatIsNeeded) {
  // The strokes' first three gather without moving the score (a thin layer), then the score
  // climbs. The prediction rule strokes on through the flat start and stops at the first
  // view whose predicted scoop (0.0085 * 1500 mg * score) brings the 60 mg + tolerance;
  // the score rule gives up after `pile_patience` strokes without gain.
  for (const bool by_prediction : {true, false}) {
    Rig rig(1500, 0.5, 7, by_prediction ? "stop-predicted.sqlite" : "stop-score.sqlite");
    rig.cell.stroke_score_gains = {0.0, 0.0, 0.0, 1.2};
    gsv::SupervisorSettings settings;
    settings.pile_stop_by_prediction = by_prediction;
    settings.pile_gathering_strokes = by_prediction;  // the fake offers the same strokes
    gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store, settings);
    const auto r = sv.dispense({60.0, gsv::Strategy::gpr});
    EXPECT_TRUE(r.within_tolerance) << r.message;
    std::vector<double> after;
    for (const auto& t : rig.store.all_trials())
      if (const auto* st = t.get_if<gs::StrokeTrial>()) after.push_back(st->score_after);
    ASSERT_FALSE(after.empty());
    if (by_prediction) {
      // 0.5 + 3 x 0 + k x 1.2 >= 61 / 12.75 = 4.78: k = 4, seven strokes before the scoop.
      ASSERT_GE(after.size(), 7u);
      const double needed = 61.0;
      EXPECT_FALSE(gsv::pile_is_enough(rig.scoop_model.predict(after[5], 1500), needed));
      EXPECT_TRUE(gsv::pile_is_enough(rig.scoop_model.predict(after[6], 1500), needed));
      EXPECT_NEAR(after[6], 5.3, 1e-9);
      EXPECT_EQ(rig.cell.inscoop_at_strokes.size(), after.size());
      EXPECT_EQ(rig.cell.scoop_paths.empty(), false);
    } else {
      EXPECT_EQ(after[0], 0.5);
      EXPECT_EQ(after[1], 0.5);  // two strokes without gain: the score rule stops here
    }
  }
  EXPECT_TRUE(gsv::pile_is_enough({61.0, 5.0}, 61.0));
  EXPECT_FALSE(gsv::pile_is_enough({60.9, 50.0}, 61.0));
}

TEST(Supervisor, RegularCaseScoopsWithoutPileBuilding) {
  Rig rig(5000, 4.0, 3, "regular.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({45.0, gsv::Strategy::gpr});
  EXPECT_EQ(r.dispense_case, gsv::DispenseCase::regular);
  EXPECT_EQ(r.pile_strokes, 0);
  EXPECT_DOUBLE_EQ(r.t_p_s, 0.0);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(rig.cell.in_target_mg(), 45.0, 1.0);
  EXPECT_GE(r.bulk_pours, 1);  // ~170 mg scooped for 45 mg: pouring beats 400 shakes
}

TEST(Supervisor, TheFirstScoopTakesThePathWhoseSeenInputsPredictTheQuickestDose) {
  // Perception aims at the wall point (25, 0) mm; the mass map shows material only under
  // the path turned half a turn, to (-25, 0) mm, and the scoop model on seen inputs
  // predicts from the band's mass.
  struct SeeingCell : fake::FakeCell {
    using FakeCell::FakeCell;
    std::optional<gsv::SeenInputs> seen_along(const gsv::ScoopPath& path) override {
      return gsv::SeenInputs{path.end.x_mm < -24.0 ? 400.0 : 5.0, 1.0, 10.0};
    }
  };
  struct SeeingModel : fake::FakeScoopModel {
    gsv::Prediction predict_inputs(const gsv::ScoopView& in) const override {
      if (!in.seen) return predict(in.score, in.container_mg);
      const double m = 0.5 * in.seen->swept_mg;
      return {m, 0.2 * m + 1.0};
    }
  };
  for (const int choices : {12, 1}) {
    granular::VirtualClock clock;
    SeeingCell cell(clock, 5000, 4.0, 3);
    SeeingModel scoop_model;
    fake::FakePourModel pour_model;
    gs::TrialStore store(fresh_store("path-choice-" + std::to_string(choices) + ".sqlite"));
    gsv::CellPorts ports = cell.ports();
    ports.scoop_model = &scoop_model;
    ports.pour_model = &pour_model;
    gsv::SupervisorSettings settings;
    settings.scoop_path_choices = choices;
    gsv::Supervisor sv(clock, gsv::builtin_simulated_cell(), ports, store, settings);
    const auto r = sv.dispense({60.0, gsv::Strategy::gpr});
    EXPECT_TRUE(r.within_tolerance) << r.message;
    ASSERT_FALSE(cell.scoop_paths.empty());
    const gsv::PointMm end = cell.scoop_paths.front().end;
    // Twelve choices: the half turn (the 200 mg band); one: perception's path as it is.
    EXPECT_NEAR(end.x_mm, choices == 12 ? -25.0 : 25.0, 1e-9) << choices;
    EXPECT_NEAR(end.y_mm, 0.0, 1e-9) << choices;
  }
  // The baselines scoop where perception aims: they have no model to choose with.
  granular::VirtualClock clock;
  SeeingCell cell(clock, 5000, 4.0, 3);
  gs::TrialStore store(fresh_store("path-choice-baseline.sqlite"));
  gsv::Supervisor sv(clock, gsv::builtin_simulated_cell(), cell.ports(), store);
  (void)sv.dispense({60.0, gsv::Strategy::baseline});
  ASSERT_FALSE(cell.scoop_paths.empty());
  EXPECT_NEAR(cell.scoop_paths.front().end.x_mm, 25.0, 1e-9);
}

TEST(Supervisor, TooSpreadMaterialIsAnEdgeCaseAboveTheMassThreshold) {
  Rig rig(3500, 0.5, 5, "spread.sqlite");  // predicts ~15 mg at this score
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({120.0, gsv::Strategy::gpr});
  EXPECT_EQ(r.dispense_case, gsv::DispenseCase::edge);
  EXPECT_GE(r.pile_strokes, 1);
  EXPECT_TRUE(r.within_tolerance) << r.message;
}

TEST(Supervisor, BaselineOnlyShakesAndStillMeetsTolerance) {
  Rig rig(2000, 2.0, 11, "baseline.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({30.0, gsv::Strategy::baseline});
  EXPECT_EQ(r.bulk_pours, 0);
  EXPECT_GT(r.shakes, 0);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(rig.cell.in_target_mg(), 30.0, 1.0);
}

TEST(Supervisor, BaselineNeedsNoModels) {
  Rig rig(2000, 2.0, 11, "nomodel.sqlite");
  gsv::CellPorts p = rig.cell.ports();
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), p, rig.store);
  EXPECT_NO_THROW(sv.dispense({25.0, gsv::Strategy::baseline}));
  EXPECT_THROW(sv.dispense({25.0, gsv::Strategy::gpr}), granular::UsageError);
}

TEST(Supervisor, OracleReadsTheTruthAndNeedsIt) {
  Rig rig(2500, 2.0, 13, "oracle.sqlite");
  gsv::Supervisor without(rig.clock, gsv::builtin_simulated_cell(), rig.ports(false), rig.store);
  EXPECT_THROW(without.dispense({50.0, gsv::Strategy::oracle}), granular::UsageError);
  EXPECT_EQ(rig.cell.motions, 0);
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({50.0, gsv::Strategy::oracle});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(rig.cell.in_target_mg(), 50.0, 1.0);
}

TEST(Supervisor, RefusesBadTargetsBeforeAnythingMoves) {
  Rig rig(600, 2.0, 1, "refuse.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  for (double target : {2.0, 4.99, 200.5, -5.0, std::nan("")}) {
    EXPECT_THROW(sv.dispense({target, gsv::Strategy::gpr}), granular::UsageError) << target;
  }
  // A tolerance outside 0.2..5 mg, refused as early, the message naming it.
  for (double tolerance : {0.0, 0.19, 5.01, -1.0, std::nan("")}) {
    try {
      (void)sv.dispense({50.0, gsv::Strategy::gpr, tolerance});
      ADD_FAILURE() << "accepted tolerance " << tolerance;
    } catch (const granular::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("tolerance"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(rig.cell.motions, 0);
  EXPECT_TRUE(rig.store.dispenses().empty());
  Rig small(400, 2.0, 1, "refuse2.sqlite");
  gsv::Supervisor sv2(small.clock, gsv::builtin_simulated_cell(), small.ports(), small.store);
  try {
    sv2.dispense({150.0, gsv::Strategy::gpr});
    FAIL() << "accepted 150 mg from 400 mg with a 300 mg reserve";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("reserve"), std::string::npos) << e.what();
  }
  EXPECT_EQ(small.cell.motions, 0);
  EXPECT_TRUE(small.store.dispenses().empty());
}

TEST(Supervisor, UndershootIsRecoveredByScoopingAgainNeverReportedAsSuccess) {
  Rig rig(2500, 3.0, 17, "undershoot.sqlite");
  rig.cell.pour_bias = 1.8;  // the cell pours far more than the model predicts
  rig.cell.pour_sd = 0.3;
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({40.0, gsv::Strategy::gpr});
  EXPECT_GE(r.undershoots, 1);
  EXPECT_GE(r.scoops, 2);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(rig.cell.in_target_mg(), 40.0, 1.0);
  // Each pour was planned on a model that had taken every earlier pour of this dispense
  // (not only at its end): the plans saw 0, 1, ... pours, never fewer than were made.
  const auto& known = rig.pour_model.known_at_plan;
  ASSERT_GE(r.bulk_pours, 2);
  ASSERT_FALSE(known.empty());
  EXPECT_EQ(known.front(), 0);
  EXPECT_TRUE(std::is_sorted(known.begin(), known.end()));
  EXPECT_GE(known.back(), r.bulk_pours - 1);
  EXPECT_EQ(rig.pour_model.added, r.bulk_pours);
}

TEST(Supervisor, RepeatedScoopsTakeFreshBandsAndPassOverPathsTheArmCannotPlan) {
  // A spread-out source (one pile stroke, once): every scoop takes little and perception
  // keeps pointing at the same band; each further scoop must go elsewhere, skipping the
  // directions the arm refuses.
  Rig rig(3500, 0.6, 29, "bands.sqlite");
  rig.cell.one_stroke_only = true;  // one stroke, once: the scoops stay small
  rig.cell.refuse_scoop = [](const gsv::ScoopPath& p) { return p.end.y_mm > 5.0; };
  gsv::SupervisorSettings settings;
  settings.scoop_band_min_gain_mg = 1e6;  // every scoop here counts as having emptied its band
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store, settings);
  const auto r = sv.dispense({60.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  const auto& paths = rig.cell.scoop_paths;
  ASSERT_GE(paths.size(), 3u);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    EXPECT_LE(paths[i].end.y_mm, 5.0) << i;  // refused paths never ran
    EXPECT_NEAR(std::hypot(paths[i].end.x_mm, paths[i].end.y_mm), 25.0,
                1e-9);  // perception's path, turned
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GT(
          std::hypot(paths[i].end.x_mm - paths[j].end.x_mm, paths[i].end.y_mm - paths[j].end.y_mm),
          8.0)
          << "scoops " << j << " and " << i << " took the same band";
  }
}

TEST(Supervisor, PileStrokesOnlyWithAnEmptyScoop) {
  // A pile stroke tilts the scoop and would pour back what an earlier scoop took.
  Rig rig(1500, 0.6, 31, "pile-empty.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({120.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  ASSERT_GE(r.scoops, 2);
  ASSERT_FALSE(rig.cell.inscoop_at_strokes.empty());
  for (double mg : rig.cell.inscoop_at_strokes) EXPECT_EQ(mg, 0.0);
}

TEST(Supervisor, AStrokeAlreadyMadeIsPassedOver) {
  // Perception proposes the same stroke while its cluster stays; it would scrape a band
  // already scraped. The pile is built from the other candidates, none of them twice.
  Rig rig(1500, 0.6, 41, "strokes-once.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({60.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  const auto& made = rig.cell.strokes_made;
  ASSERT_GE(made.size(), 2u);
  for (std::size_t i = 0; i < made.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_FALSE(
          std::hypot(made[i].from.x_mm - made[j].from.x_mm, made[i].from.y_mm - made[j].from.y_mm) <
              1.0 &&
          std::hypot(made[i].to.x_mm - made[j].to.x_mm, made[i].to.y_mm - made[j].to.y_mm) < 1.0)
          << "strokes " << j << " and " << i << " are the same";

  // With one candidate only, it runs once and the scoop follows.
  Rig one(1500, 0.6, 43, "strokes-one.sqlite");
  one.cell.one_stroke_only = true;
  gsv::Supervisor sv1(one.clock, gsv::builtin_simulated_cell(), one.ports(), one.store);
  const auto r1 = sv1.dispense({20.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r1.within_tolerance) << r1.message;
  EXPECT_EQ(one.cell.strokes_made.size(), 1u);
}

TEST(Supervisor, AStalledThinSourceIsDeliveredInPortions) {
  // Re-scoops into a part-full scoop take little (a thin layer) and strokes need an empty
  // scoop: the supervisor empties what it holds into the target as a portion, gathers again
  // and owes only the rest. The result counts every portion; re-scoops dive shallower.
  Rig rig(1500, 0.6, 37, "portions.sqlite");
  rig.cell.rescoop_factor = 0.02;
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({150.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_GE(r.portions, 1);
  EXPECT_EQ(rig.cell.transfers, r.portions + 1);
  EXPECT_NEAR(rig.cell.in_target_mg(), 150.0, 1.0);
  EXPECT_NEAR(r.dispensed_mg, rig.cell.in_target_mg(), 0.2);
  for (double mg : rig.cell.inscoop_at_strokes) EXPECT_EQ(mg, 0.0);
  ASSERT_EQ(rig.cell.scoop_dives.size(), static_cast<std::size_t>(r.scoops));
  EXPECT_EQ(rig.cell.scoop_dives.front(), gsv::ScoopDive::capture);
  EXPECT_NE(std::count(rig.cell.scoop_dives.begin(), rig.cell.scoop_dives.end(),
                       gsv::ScoopDive::keep_load),
            0);
}

TEST(Supervisor, WithPileDiveAnEmptyScoopAtABuiltPileDivesAsForAPile) {
  // The edge case of the first test: strokes build the pile, then the scoop. With
  // pile_dive every scoop into an empty scoop after the strokes dives as for a pile; without
  // it, as on a layer.
  for (const bool pile_dive : {false, true}) {
    Rig rig(1500, 0.5, 7, pile_dive ? "pile-dive.sqlite" : "no-pile-dive.sqlite");
    gsv::SupervisorSettings settings;
    settings.pile_dive = pile_dive;
    gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store, settings);
    const gsv::DispenseResult r = sv.dispense({60.0, gsv::Strategy::gpr});
    EXPECT_TRUE(r.within_tolerance) << r.message;
    ASSERT_GE(r.pile_strokes, 1);
    ASSERT_FALSE(rig.cell.scoop_dives.empty());
    EXPECT_EQ(rig.cell.scoop_dives.front(),
              pile_dive ? gsv::ScoopDive::pile : gsv::ScoopDive::capture)
        << "pile_dive " << pile_dive;
    EXPECT_EQ(std::count(rig.cell.scoop_dives.begin(), rig.cell.scoop_dives.end(),
                         gsv::ScoopDive::pile) > 0,
              pile_dive);
  }
}

TEST(Supervisor, AfterAPortionStrokesGatherTowardWhereTheRestLies) {
  // The scoops took the material near the dispense's pile point; after a portion the next
  // view's wall point (nearest where the rest lies) is where strokes and scoops end.
  Rig rig(1500, 0.6, 37, "portions-repile.sqlite");
  rig.cell.rescoop_factor = 0.02;
  rig.cell.wall_point_turns_at_transfer = true;
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({150.0, gsv::Strategy::baseline});
  EXPECT_TRUE(r.within_tolerance) << r.message;
  ASSERT_GE(r.portions, 1);
  ASSERT_FALSE(rig.cell.scoop_paths.empty());
  ASSERT_FALSE(rig.cell.stroke_ends.empty());
  // The first scoop and first stroke end at (25, 0); the last scoop after the portions at
  // the turned point, and so does the last stroke (short of it along the stroke).
  EXPECT_NEAR(rig.cell.scoop_paths.front().end.x_mm, 25.0, 1e-9);
  const gsv::PointMm last_end = rig.cell.scoop_paths.back().end;
  EXPECT_GT(std::hypot(last_end.x_mm - 25.0, last_end.y_mm), 20.0)
      << "the scoops after a portion still end at the first pile point";
  const gsv::PointMm last_stroke = rig.cell.stroke_ends.back();
  EXPECT_LT(std::hypot(last_stroke.x_mm - last_end.x_mm, last_stroke.y_mm - last_end.y_mm), 6.0);
}

TEST(Supervisor, AFaultAfterPortionsRecordsWhatTheTargetHolds) {
  // The scoops stall, portions go into the target, then the scoop limit ends the dispense:
  // the failure's record says what the portions delivered (the target holds it), not 0.
  Rig rig(1500, 0.6, 37, "portions-fault.sqlite");
  rig.cell.rescoop_factor = 0.02;
  gsv::CellConfig cell = gsv::builtin_simulated_cell();
  cell.limits.max_scoops = 8;
  gsv::Supervisor sv(rig.clock, cell, rig.ports(), rig.store);
  std::string message;
  try {
    (void)sv.dispense({190.0, gsv::Strategy::baseline});
    FAIL() << "expected a cell fault";
  } catch (const granular::CellFault& e) {
    message = e.what();
  }
  ASSERT_GE(rig.cell.transfers, 1) << message;
  const auto all = rig.store.dispenses();
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].state, gs::DispenseState::failed);
  EXPECT_GT(all[0].dispensed_mg, 1.0);
  EXPECT_NEAR(all[0].dispensed_mg, rig.cell.in_target_mg(), 0.2);
  // The supervisor never reads the truth (that is the referee's, around a dispense).
  EXPECT_FALSE(all[0].true_dispensed_mg.has_value());
  EXPECT_NE(message.find("delivered in"), std::string::npos) << message;
}

TEST(Supervisor, GivesUpWithACellFaultAndRecordsTheFailure) {
  Rig rig(2500, 3.0, 19, "giveup.sqlite");
  rig.cell.onset_deg = 200.0;  // nothing ever falls when shaking
  gsv::CellConfig cell = gsv::builtin_simulated_cell();
  cell.limits.max_shakes = 5;
  gsv::Supervisor sv(rig.clock, cell, rig.ports(), rig.store);
  EXPECT_THROW(sv.dispense({40.0, gsv::Strategy::baseline}), granular::CellFault);
  const auto all = rig.store.dispenses();
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].state, gs::DispenseState::failed);
  EXPECT_NE(all[0].message.find("shakes"), std::string::npos);
  EXPECT_GT(rig.cell.max_tilt_seen, gsv::SupervisorSettings{}.shake_tilt_start_deg);
}

TEST(Supervisor, RecoversAnUnfinishedDispenseBeforeTheNextRequest) {
  Rig rig(2000, 3.0, 23, "recover.sqlite");
  gs::DispenseRecord crashed;
  crashed.cell = "simulated";
  crashed.material = "silica_sand_70mesh";
  crashed.strategy = "gpr";
  crashed.target_mg = 80;
  const auto crashed_id = rig.store.begin_dispense(crashed);
  rig.cell.put_in_scoop(35.0);  // what the crash left in the scoop
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({50.0, gsv::Strategy::gpr});
  EXPECT_EQ(rig.cell.empties, 1);
  EXPECT_EQ(rig.store.dispense(crashed_id)->state, gs::DispenseState::recovered);
  EXPECT_TRUE(r.within_tolerance) << r.message;
  EXPECT_NEAR(rig.cell.in_target_mg(), 50.0, 1.0);  // the leftover 35 mg went back, not along
  EXPECT_TRUE(rig.store.unfinished_dispenses().empty());
}

TEST(Supervisor, JsonHasTheIssuesKeys) {
  Rig rig(2000, 3.0, 29, "json.sqlite");
  gsv::Supervisor sv(rig.clock, gsv::builtin_simulated_cell(), rig.ports(), rig.store);
  const auto r = sv.dispense({70.0, gsv::Strategy::gpr});
  const auto j = nlohmann::json::parse(gsv::to_json(r));
  for (const char* key : {"target_mg", "dispensed_mg", "true_dispensed_mg", "error_mg",
                          "within_tolerance", "case", "strategy", "t_o_s", "t_p_s", "t_s_s",
                          "t_d_s", "t_t_s", "scoops", "pile_strokes", "bulk_pours", "shakes"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_DOUBLE_EQ(j["target_mg"].get<double>(), 70.0);
  EXPECT_EQ(j["strategy"], "gpr");
  EXPECT_EQ(j["case"], "edge");
  EXPECT_DOUBLE_EQ(j["dispensed_mg"].get<double>(), r.dispensed_mg);
  EXPECT_EQ(j["shakes"].get<int>(), r.shakes);
}
