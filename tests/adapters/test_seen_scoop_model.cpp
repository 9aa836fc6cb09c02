// The seen scoop model fitted from a store: old trials without seen inputs are the paper
// model's only; the seen GP explains what the score does not; its inverse over the score
// returns a plan whose predicted mean is the desired mass.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/scratch.hpp"
#include "granular/adapters/seen_scoop_model.hpp"
#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"

namespace ga = granular::adapters;
namespace gsv = granular::supervisor;
namespace gs = granular::store;

namespace {

// The synthetic world: the band's mass grows with the score but also varies beside it
// (where the path happens to fall); the scoop takes 40 % of what lies under it.
double swept_of(int i, double score) {
  return 40.0 * score + 120.0 * std::sin(7.0 * i);
}
double scooped_of(double swept_mg) {
  return 0.4 * swept_mg;
}
double score_of(int i) {
  return 2.0 + 7.0 * std::fmod(0.618034 * i, 1.0);
}
double container_of(int i) {
  return 1000.0 + 2000.0 * std::fmod(0.41421 * i, 1.0);
}

void add_old_trials(gs::TrialStore& store, int count) {
  for (int i = 0; i < count; ++i) {
    const double s = score_of(i);
    store.add_trial(gs::TrialRecord{{.cell = "c", .material = "m", .training = true},
                                    gs::ScoopTrial{.score = s,
                                                   .container_mg = container_of(i),
                                                   .scooped_mg = scooped_of(swept_of(i, s))}});
  }
}

void add_seen_trials(gs::TrialStore& store, int first, int count) {
  for (int i = first; i < first + count; ++i) {
    const double s = score_of(i), swept = swept_of(i, s);
    store.add_trial(gs::TrialRecord{{.cell = "c", .material = "m", .training = true},
                                    gs::ScoopTrial{.score = s,
                                                   .container_mg = container_of(i),
                                                   .swept_mg = swept,
                                                   .lip_height_mm = 0.1 * s,
                                                   .path_in_material_mm = 20.0 - s,
                                                   .scooped_mg = scooped_of(swept)}});
  }
}

gsv::ScoopView view(int i) {
  const double s = score_of(i);
  return {s, container_of(i), gsv::SeenInputs{swept_of(i, s), 0.1 * s, 20.0 - s}};
}

}  // namespace

TEST(SeenScoopModel, OldTrialsWithoutSeenInputsFitThePaperModelOnly) {
  gs::TrialStore store(granular::testing::scratch_file("seen-old.sqlite"));
  add_old_trials(store, 20);
  ga::SeenScoopModel seen;
  seen.refit(store, "c", "m");
  ga::GprScoopModel paper;
  paper.refit(store, "c", "m");
  ASSERT_TRUE(seen.ready());
  EXPECT_FALSE(seen.sees());
  // Every prediction is the paper model's, with or without a seen view.
  for (int i = 30; i < 34; ++i) {
    const gsv::ScoopView v = view(i);
    EXPECT_DOUBLE_EQ(seen.predict_inputs(v).mean_mg,
                     paper.predict(v.score, v.container_mg).mean_mg);
    seen.set_view(v);
    EXPECT_DOUBLE_EQ(seen.predict(v.score, v.container_mg).mean_mg,
                     paper.predict(v.score, v.container_mg).mean_mg);
    EXPECT_DOUBLE_EQ(seen.score_for(100.0, v.container_mg), paper.score_for(100.0, v.container_mg));
  }
}

TEST(SeenScoopModel, FitsOnTheTrialsThatHaveSeenInputsAndExplainsWhatTheScoreDoesNot) {
  gs::TrialStore store(granular::testing::scratch_file("seen-mixed.sqlite"));
  add_old_trials(store, 15);
  add_seen_trials(store, 15, 40);
  ga::SeenScoopModel seen;
  seen.refit(store, "c", "m");
  ga::GprScoopModel paper;
  paper.refit(store, "c", "m");
  ASSERT_TRUE(seen.sees());
  EXPECT_EQ(seen.seen_model().trials().size(), 40U);  // the old ones are not in it
  double seen_sq = 0.0, paper_sq = 0.0;
  const int n = 20;
  for (int i = 100; i < 100 + n; ++i) {
    const gsv::ScoopView v = view(i);
    const double actual = scooped_of(v.seen->swept_mg);
    seen_sq += std::pow(seen.predict_inputs(v).mean_mg - actual, 2);
    paper_sq += std::pow(paper.predict(v.score, v.container_mg).mean_mg - actual, 2);
  }
  const double seen_rmse = std::sqrt(seen_sq / n), paper_rmse = std::sqrt(paper_sq / n);
  EXPECT_LT(seen_rmse, 5.0);
  EXPECT_GT(paper_rmse, 4.0 * seen_rmse);
  // A view without seen inputs (a perception without a mass map): the paper's prediction.
  const gsv::ScoopView blind{5.0, 2000.0, std::nullopt};
  EXPECT_DOUBLE_EQ(seen.predict_inputs(blind).mean_mg, paper.predict(5.0, 2000.0).mean_mg);
  // An online trial with seen inputs joins the seen GP.
  seen.add_inputs(view(200), 50.0);
  EXPECT_EQ(seen.seen_model().trials().size(), 41U);
}

TEST(SeenScoopModel, InverseOverTheScoreMeetsTheDesiredMass) {
  gs::TrialStore store(granular::testing::scratch_file("seen-inverse.sqlite"));
  add_seen_trials(store, 0, 40);
  ga::SeenScoopModel seen;
  seen.refit(store, "c", "m");
  ASSERT_TRUE(seen.sees());
  // The view: a spread layer (score 3); the plan is the score to build for 100 mg.
  const gsv::ScoopView now{3.0, 2000.0, gsv::SeenInputs{120.0, 0.3, 17.0}};
  seen.set_view(now);
  const double before = seen.predict(3.0, 2000.0).mean_mg;
  EXPECT_DOUBLE_EQ(before, seen.predict_inputs(now).mean_mg);  // the view itself
  for (double desired : {70.0, 100.0, 130.0}) {
    const double score = seen.score_for(desired, 2000.0);
    const auto [lo, hi] = seen.seen_model().input_range(0);
    EXPECT_GE(score, lo);
    EXPECT_LE(score, hi);
    EXPECT_NEAR(seen.predict(score, 2000.0).mean_mg, desired, 0.05) << desired;
    // The seen inputs moved with the score from the view's (the band's mass grows).
    EXPECT_GT(seen.seen_at(score)->swept_mg, 120.0) << desired;
  }
}

TEST(SeenScoopModel, ChoiceByName) {
  EXPECT_EQ(ga::scoop_model_kind_from_string("seen"), ga::ScoopModelKind::seen);
  EXPECT_EQ(ga::scoop_model_kind_from_string("paper"), ga::ScoopModelKind::paper);
  EXPECT_THROW((void)ga::scoop_model_kind_from_string("blind"), granular::UsageError);
}
