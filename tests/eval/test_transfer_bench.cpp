// The transfer bench's pieces: its suite name, the store a held-out material starts from (the
// other materials' trials, none of its own), and the goal read off its arms.
#include <gtest/gtest.h>

#include <cmath>

#include "fake_backends.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/transfer_bench.hpp"
#include "granular/store/store.hpp"

using namespace granular::eval;
using evalfake::TempPath;
namespace store = granular::store;

namespace {

store::TrialRecord scoop(const std::string& material, double scooped_mg,
                         std::optional<std::int64_t> dispense = std::nullopt) {
  return store::TrialRecord{{.dispense_id = dispense,
                             .cell = "simulated",
                             .material = material,
                             .training = !dispense.has_value(),
                             .started_s = 1.0,
                             .duration_s = 5.0},
                            store::ScoopTrial{.score = 6.0,
                                              .container_mg = 2000.0,
                                              .inscoop_before_mg = 0.0,
                                              .scooped_mg = scooped_mg}};
}

TransferArm arm(const std::string& material, int trials, bool transfer, double within,
                double t_o_s) {
  TransferArm a;
  a.material = material;
  a.trials = trials;
  a.trained_cycles = trials;
  a.transfer = transfer;
  a.ready = true;
  a.summary.runs = 20;
  a.summary.within_tolerance_rate = within;
  a.summary.mean_t_o_s = t_o_s;
  return a;
}

}  // namespace

TEST(TransferBench, SuiteNameCarriesTheRequestCount) {
  EXPECT_EQ(transfer_suite_size("transfer:20"), 20);
  EXPECT_FALSE(transfer_suite_size("paper").has_value());
  EXPECT_FALSE(transfer_suite_size("thin:20").has_value());
  EXPECT_THROW((void)transfer_suite_size("transfer:0"), granular::UsageError);
  EXPECT_THROW((void)transfer_suite_size("transfer:2x"), granular::UsageError);
  EXPECT_THROW((void)transfer_suite_size("transfer:"), granular::UsageError);
}

// The held-out material's store starts with every other material's trials and none of its
// own, and copied trials no longer point at the source store's dispenses.
TEST(TransferBench, HeldOutStoreHoldsTheOtherMaterialsOnly) {
  TempPath from_path("from.sqlite"), to_path("to.sqlite");
  store::TrialStore from(from_path.path);
  for (int i = 0; i < 3; ++i) (void)from.add_trial(scoop("sand", 100.0 + i));
  for (int i = 0; i < 2; ++i) (void)from.add_trial(scoop("salt", 50.0 + i));
  store::DispenseRecord d;
  d.cell = "simulated";
  d.material = "salt";
  const std::int64_t id = from.begin_dispense(d);
  (void)from.add_trial(scoop("salt", 60.0, id));
  store::TrialStore to(to_path.path);
  EXPECT_EQ(copy_trials_except(from, to, "sand"), 3u);
  EXPECT_EQ(to.trial_count(store::TrialKind::scoop, "simulated", "sand"), 0u);
  const auto salt = to.trials(store::TrialKind::scoop, "simulated", "salt");
  ASSERT_EQ(salt.size(), 3u);
  EXPECT_DOUBLE_EQ(salt[0].get<store::ScoopTrial>().scooped_mg, 50.0);
  for (const auto& t : salt) EXPECT_FALSE(t.dispense_id.has_value());
}

// The goal: with transfer after 20 cycles, 100 % within and at most 1.3x the mean t_o of the
// plain fit after 100; an arm whose models were not ready does not count as met.
TEST(TransferBench, GoalComparesTwentyCyclesWithTransferToAHundredWithout) {
  TransferBenchResult r;
  r.materials = {"sand", "salt", "sugar"};
  r.trial_counts = {20, 100};
  r.arms = {arm("sand", 20, false, 0.95, 60.0), arm("sand", 20, true, 1.0, 50.0),
            arm("sand", 100, false, 1.0, 40.0), arm("sand", 100, true, 1.0, 41.0),
            arm("salt", 20, true, 1.0, 60.0),   arm("salt", 100, false, 1.0, 40.0),
            arm("sugar", 20, true, 1.0, 30.0),  arm("sugar", 100, false, 1.0, 40.0)};
  r.arms[6].ready = false;
  const auto goals = transfer_goals(r);
  ASSERT_EQ(goals.size(), 3u);
  EXPECT_TRUE(goals[0].met());
  EXPECT_NEAR(*goals[0].t_o_ratio, 1.25, 1e-12);
  EXPECT_FALSE(goals[1].met()) << "1.5x the 100-cycle mean t_o";
  EXPECT_NEAR(*goals[1].t_o_ratio, 1.5, 1e-12);
  EXPECT_FALSE(goals[2].met()) << "not ready";
  EXPECT_FALSE(goals[2].within_rate.has_value());
  const auto j = to_json(r);
  EXPECT_EQ(j["goals"][0]["met"], true);
  EXPECT_EQ(j["arms"].size(), 8u);
  EXPECT_NE(to_text(r).find("not met"), std::string::npos);
  const std::string html = render_transfer_html(r);
  EXPECT_NE(html.find("id=\"transfer-sand\""), std::string::npos);
}
