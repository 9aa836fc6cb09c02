// The decisions on their own: bulk pour or not, the scoop's aim, the fine tuner, phase times.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "common/fake_cell.hpp"
#include "granular/supervisor/expected_time.hpp"
#include "granular/supervisor/fine_tuner.hpp"
#include "granular/supervisor/phase_timer.hpp"

namespace gsv = granular::supervisor;
namespace gs = granular::store;

namespace {

gs::TrialRecord trial(double duration_s, gs::TrialData data) {
  return gs::TrialRecord{{.duration_s = duration_s}, std::move(data)};
}

gsv::TimingModel measured_timing(double shake_s, double removed_mg) {
  gsv::TimingModel timing{gsv::SupervisorSettings{}};
  timing.learn({}, {trial(8, gs::ScoopTrial{})}, {trial(5, gs::PourTrial{})},
               {trial(shake_s, gs::ShakeTrial{.removed_mg = removed_mg})});
  return timing;
}

}  // namespace

TEST(TimingModel, LearnsMeansFromTrialsAndKeepsPriorsOtherwise) {
  gsv::SupervisorSettings s;
  gsv::TimingModel t{s};
  EXPECT_FALSE(t.measured());
  EXPECT_DOUBLE_EQ(t.shake_s, s.prior_shake_s);
  t.learn(
      {trial(4, gs::StrokeTrial{.score_before = 1.0, .score_after = 1.6}),
       trial(6, gs::StrokeTrial{.score_before = 1.6, .score_after = 2.0})},
      {}, {trial(7, gs::PourTrial{})},
      {trial(2, gs::ShakeTrial{.removed_mg = 0.4}), trial(4, gs::ShakeTrial{.removed_mg = 0.2})});
  EXPECT_TRUE(t.measured());
  EXPECT_DOUBLE_EQ(t.stroke_s, 5.0);
  EXPECT_NEAR(t.score_gain_per_stroke, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(t.pour_s, 7.0);
  EXPECT_DOUBLE_EQ(t.shake_s, 3.0);
  EXPECT_NEAR(t.removed_per_shake_mg, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(t.scoop_s, s.prior_scoop_s);
  // 10.5 mg to remove at 0.3 mg per 3 s shake: 35 shakes + 1.
  EXPECT_NEAR(t.fine_tune_s(11.0, 1.0), 3.0 * (10.5 / 0.3 + 1.0), 1e-9);
  EXPECT_DOUBLE_EQ(t.fine_tune_s(0.4, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(t.pile_s(1.2, 10), 3 * 5.0);
  EXPECT_DOUBLE_EQ(t.pile_s(100, 4), 4 * 5.0);
}

TEST(TimingModel, LearnsTheReScoopGainAndThePourMissesOfDispenses) {
  gsv::SupervisorSettings s;
  gsv::TimingModel t{s};
  EXPECT_DOUBLE_EQ(t.rescoop_fraction, s.prior_rescoop_fraction);
  EXPECT_DOUBLE_EQ(t.pour_relative_sd, s.prior_pour_relative_sd);
  auto in_dispense = [](gs::TrialRecord r, std::int64_t id) {
    r.dispense_id = id;
    return r;
  };
  // Dispense 1: first scoop 40 mg, two re-scoops of 10 mg; a training re-scoop (no
  // dispense) and dispense 2's re-scoop without a first scoop of its own are not counted.
  t.learn({},
          {in_dispense(trial(6, gs::ScoopTrial{.inscoop_before_mg = 0.0, .scooped_mg = 40.0}), 1),
           in_dispense(trial(5, gs::ScoopTrial{.inscoop_before_mg = 40.0, .scooped_mg = 10.0}), 1),
           in_dispense(trial(5, gs::ScoopTrial{.inscoop_before_mg = 50.0, .scooped_mg = 10.0}), 1),
           trial(5, gs::ScoopTrial{.inscoop_before_mg = 30.0, .scooped_mg = 30.0}),
           in_dispense(trial(5, gs::ScoopTrial{.inscoop_before_mg = 30.0, .scooped_mg = 30.0}), 2)},
          {in_dispense(trial(5, gs::PourTrial{.predicted_mg = 100.0, .poured_mg = 105.0}), 1),
           trial(5, gs::PourTrial{.poured_mg = 50.0})},
          {});
  const double w = s.prior_rescoop_weight;
  EXPECT_NEAR(t.rescoop_fraction, (w * s.prior_rescoop_fraction + 0.25 + 0.25) / (w + 2), 1e-12);
  const double pw = s.prior_pour_relative_weight, p0 = s.prior_pour_relative_sd;
  EXPECT_NEAR(t.pour_relative_sd, std::sqrt((pw * p0 * p0 + 0.05 * 0.05) / (pw + 1)), 1e-12);
  // The spread a pour is planned with: the larger of the model's and the measured misses.
  EXPECT_NEAR(t.pour_sd_mg({50.0, 1.0}, 100.0), t.pour_relative_sd * 100.0, 1e-12);
  EXPECT_DOUBLE_EQ(t.pour_sd_mg({50.0, 9.0}, 100.0), 9.0);
}

TEST(TimingModel, OneWildPourMissCountsAtMostTheMaximalRelativeMiss) {
  gsv::SupervisorSettings s;
  gsv::TimingModel t{s};
  gs::TrialRecord wild = trial(5, gs::PourTrial{.predicted_mg = 123.0, .poured_mg = 765.0});
  wild.dispense_id = 1;
  t.learn({}, {}, {wild}, {});
  const double pw = s.prior_pour_relative_weight, p0 = s.prior_pour_relative_sd;
  const double m = s.pour_miss_max_relative;
  EXPECT_NEAR(t.pour_relative_sd, std::sqrt((pw * p0 * p0 + m * m) / (pw + 1)), 1e-12);
  // Uncapped it would have been (765 - 123) / 123 = 5.2, an sd of about 2.3.
  EXPECT_LT(t.pour_relative_sd, 0.5);
}

TEST(BulkPour, SmallExcessIsShakenLargeExcessIsPouredShortOfTheTarget) {
  fake::FakePourModel pour;
  const gsv::SupervisorSettings s;
  const auto timing = measured_timing(3.0, 0.3);
  const auto small = gsv::decide_bulk_pour(0.9, 60.9, 1.0, &pour, timing, s);
  EXPECT_FALSE(small.pour);
  const auto large = gsv::decide_bulk_pour(40.0, 100.0, 1.0, &pour, timing, s);
  ASSERT_TRUE(large.pour);
  EXPECT_TRUE(large.by_expected_time);
  EXPECT_LT(large.expected_s, large.expected_shakes_only_s);
  // Aimed so it does not undershoot: under 10 % chance of pouring more than excess + tolerance.
  const double z = (40.0 + 1.0 - large.predicted.mean_mg) / large.predicted.sd_mg;
  EXPECT_GT(gsv::normal_cdf(z), 0.9);
  EXPECT_GT(large.predicted.mean_mg, 20.0);
}

TEST(BulkPour, CheapShakesMakePouringNotWorthIt) {
  fake::FakePourModel pour;
  // Shakes that remove 5 mg each in 1 s: 12 mg excess is faster to shake off.
  const auto timing = measured_timing(1.0, 5.0);
  const auto d = gsv::decide_bulk_pour(12.0, 72.0, 1.0, &pour, timing, gsv::SupervisorSettings{});
  EXPECT_FALSE(d.pour);
  EXPECT_TRUE(d.by_expected_time);
}

TEST(BulkPour, PaperThresholdsDecideWhileTimesAreUnmeasured) {
  fake::FakePourModel pour;
  const gsv::SupervisorSettings s;
  const gsv::TimingModel unmeasured{s};
  EXPECT_FALSE(gsv::decide_bulk_pour(4.0, 64.0, 1.0, &pour, unmeasured, s).pour);
  const auto big = gsv::decide_bulk_pour(12.0, 72.0, 1.0, &pour, unmeasured, s);
  EXPECT_TRUE(big.pour);
  EXPECT_FALSE(big.by_expected_time);
  EXPECT_NEAR(big.desired_pour_mg, 12.0 - s.fallback_leave_mg, 1e-12);
  EXPECT_FALSE(gsv::decide_bulk_pour(12.0, 72.0, 1.0, nullptr, unmeasured, s).pour);
}

TEST(ScoopPlan, BuildsAPileWhenTheMaterialIsSpreadAndAimsAboveTheTarget) {
  fake::FakeScoopModel scoop;
  const auto timing = measured_timing(3.0, 0.3);
  // Score 0.5 at 1500 mg scoops ~6 mg: 60 mg as it is would take some twenty scoops.
  const auto plan = gsv::plan_scoop(60.0, 1500.0, 0.5, 1.0, true, 12, scoop, timing);
  EXPECT_GT(plan.score_needed, 0.5);
  EXPECT_GT(plan.desired_mg, 61.0);
  EXPECT_GT(plan.predicted.mean_mg, 60.0);
  EXPECT_NEAR(plan.predicted.mean_mg, fake::scoop_mean_mg(plan.score_needed, 1500.0), 1e-9);
  // Regular case: the score stays.
  const auto regular = gsv::plan_scoop(60.0, 1500.0, 0.5, 1.0, false, 12, scoop, timing);
  EXPECT_DOUBLE_EQ(regular.score_needed, 0.5);
}

TEST(ScoopPlan, ScoopsTheViewAsItIsWhenAFewScoopsAreQuickerThanStrokes) {
  fake::FakeScoopModel scoop;
  const auto timing = measured_timing(3.0, 0.3);
  // Score 3 at 1500 mg scoops ~38 mg: two re-scoops at half that (the prior) make 60 mg
  // sooner (3 x 8 s) than the six strokes to score 4.8 (30 s) and a scoop.
  const auto plan = gsv::plan_scoop(60.0, 1500.0, 3.0, 1.0, true, 12, scoop, timing);
  EXPECT_DOUBLE_EQ(plan.score_needed, 3.0);
  EXPECT_NEAR(plan.predicted.mean_mg, fake::scoop_mean_mg(3.0, 1500.0), 1e-9);
  // Where re-scoops have gained next to nothing, the same view gets a pile first.
  gsv::TimingModel poor = timing;
  poor.rescoop_fraction = 0.05;
  EXPECT_GT(gsv::plan_scoop(60.0, 1500.0, 3.0, 1.0, true, 12, scoop, poor).score_needed, 3.0);
}

TEST(FineTuner, TiltsFurtherWhenNothingFallsAndBacksOffWhenTooMuchDoes) {
  gsv::SupervisorSettings s;
  gsv::FineTuner tuner(s, 20.0, 1.0);
  const gsv::ShakeCommand first = tuner.next(5.0);
  EXPECT_DOUBLE_EQ(first.tilt_deg, 20.0);
  EXPECT_EQ(first.hold, s.shake_hold);  // nothing known yet: the full hold
  tuner.observe(5.0, 0.0, first);
  EXPECT_DOUBLE_EQ(tuner.tilt_deg(), 20.0 + s.shake_tilt_step_deg);
  tuner.observe(1.0, 3.0, tuner.next(1.0));  // took it far under the target
  EXPECT_DOUBLE_EQ(tuner.tilt_deg(), 20.0);
  tuner.observe(4.0, 1.5, tuner.next(4.0));  // about the aim (2 mg): stays
  EXPECT_DOUBLE_EQ(tuner.tilt_deg(), 20.0);
  gsv::FineTuner clamped(s, 500.0, 1.0);
  EXPECT_DOUBLE_EQ(clamped.tilt_deg(), s.shake_tilt_max_deg);
}

TEST(FineTuner, ShortensTheShakeNearTheTargetAndMoreAtATighterTolerance) {
  gsv::SupervisorSettings s;
  auto hold_after_a_big_shake = [&](double tolerance_mg, double excess_mg) {
    gsv::FineTuner tuner(s, 20.0, tolerance_mg);
    tuner.observe(6.0, 0.8, tuner.next(6.0));  // 0.8 mg fell at the full hold
    return tuner.next(excess_mg).hold;
  };
  // Far from the target the shake keeps its full hold.
  EXPECT_EQ(hold_after_a_big_shake(0.5, 4.0), s.shake_hold);
  // Near it the hold shrinks, more at +/-0.5 mg than at +/-1 mg, never under the floor.
  const auto at_1 = hold_after_a_big_shake(1.0, 0.5);
  const auto at_05 = hold_after_a_big_shake(0.5, 0.3);
  EXPECT_LT(at_1, s.shake_hold);
  EXPECT_LT(at_05, at_1);
  EXPECT_GE(at_05.count(), static_cast<std::int64_t>(s.shake_min_hold_fraction *
                                                     static_cast<double>(s.shake_hold.count())));
  // Expected removal (0.8 mg x hold fraction) within half the room above the re-scoop line.
  const double fraction_05 = std::chrono::duration<double>(at_05).count() /
                             std::chrono::duration<double>(s.shake_hold).count();
  EXPECT_LE(0.8 * fraction_05, 0.5 * (0.3 + s.low_fraction_of_tolerance * 0.5) + 1e-9);
  // A short shake's removal is scaled to the full hold: 0.1 mg in a quarter hold counts as
  // 0.4 mg, so the next hold near the target is shorter than after 0.1 mg at the full hold.
  gsv::FineTuner quarter(s, 20.0, 0.5);
  gsv::ShakeCommand short_cmd{20.0, s.shake_duty, s.shake_hold / 4};
  quarter.observe(3.0, 0.1, short_cmd);
  gsv::FineTuner full(s, 20.0, 0.5);
  full.observe(3.0, 0.1, gsv::ShakeCommand{20.0, s.shake_duty, s.shake_hold});
  EXPECT_LT(quarter.next(0.2).hold, full.next(0.2).hold);
}

TEST(FineTuner, TheFirstShakeStartsUnderWhereTheStoresShakesAtThisLoadFlowed) {
  gsv::SupervisorSettings s;
  const double step = s.shake_tilt_step_deg;
  auto shake = [](double inscoop_mg, double tilt_deg, double removed_mg) {
    return trial(2.6, gs::ShakeTrial{.tilt_deg = tilt_deg,
                                     .duration_ms = 600.0,
                                     .inscoop_mg = inscoop_mg,
                                     .removed_mg = removed_mg});
  };
  // Oldest first: a light load flowed from 32 deg, a heavy one from 29.5 deg (it moved
  // nothing at 28); the latest shake is the heavy load's.
  const std::vector<gs::TrialRecord> shakes = {shake(40.0, 30.5, 0.01), shake(40.0, 32.0, 0.6),
                                               shake(38.0, 32.75, 1.2), shake(150.0, 28.0, 0.0),
                                               shake(150.0, 29.5, 1.1), shake(140.0, 30.25, 2.0)};
  // Each load starts half a step under the least tilt that flowed at a similar load.
  EXPECT_DOUBLE_EQ(gsv::first_shake_tilt_deg(shakes, 45.0, s), 32.0 - 0.5 * step);
  EXPECT_DOUBLE_EQ(gsv::first_shake_tilt_deg(shakes, 130.0, s), 29.5 - 0.5 * step);
  // No shake at a similar load: the latest that removed anything, two steps under it.
  EXPECT_DOUBLE_EQ(gsv::first_shake_tilt_deg(shakes, 500.0, s), 30.25 - 2.0 * step);
  // A fresh store: the settings' start.
  EXPECT_DOUBLE_EQ(gsv::first_shake_tilt_deg({}, 45.0, s), s.shake_tilt_start_deg);
}

TEST(PhaseTimer, AccumulatesClockTimePerPhase) {
  granular::VirtualClock clock;
  gsv::PhaseTimer timer(clock);
  timer.enter(gsv::Phase::scoop);
  clock.sleep_for(std::chrono::seconds(2));
  timer.enter(gsv::Phase::pile);
  clock.sleep_for(std::chrono::seconds(3));
  timer.enter(gsv::Phase::scoop);
  clock.sleep_for(std::chrono::milliseconds(500));
  EXPECT_DOUBLE_EQ(timer.seconds(gsv::Phase::scoop), 2.5);
  timer.stop();
  clock.sleep_for(std::chrono::seconds(9));
  EXPECT_DOUBLE_EQ(timer.seconds(gsv::Phase::scoop), 2.5);
  EXPECT_DOUBLE_EQ(timer.seconds(gsv::Phase::pile), 3.0);
  EXPECT_DOUBLE_EQ(timer.seconds(gsv::Phase::adjust), 0.0);
}
