// The bench's bookkeeping with a scripted runner: order of runs, summaries as the paper
// defines them, failures, seeds, the JSON keys and the text tables.
#include <gtest/gtest.h>

#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "granular/common/errors.hpp"
#include "granular/eval/bench.hpp"
#include "granular/eval/progress_bar.hpp"

using namespace granular::eval;
using granular::CellFault;
using granular::UsageError;

namespace {

/// Times per strategy: gpr t_o = 20 + index, baseline 50 + 2 index, gpr-no-pour 30 + index,
/// oracle 15 + index; request 3 with baseline fails; request 2 with gpr misses its tolerance.
/// With `truth`, results carry a true dispensed mass: 0.2 mg under the scale's, except
/// baseline's request 1, where the truth is 1.3 mg over the target (the scale said +0.5).
class ScriptedRunner : public RequestRunner {
 public:
  DispenseResult run(const BenchRequest& q, Strategy s, std::uint64_t seed) override {
    {
      const std::lock_guard lock(mutex);
      calls.push_back({q.index, s, seed});
    }
    if (q.index == 3 && s == Strategy::baseline) throw CellFault("scoops ran out");
    DispenseResult r;
    r.target_mg = q.target_mg;
    r.strategy = s;
    const double i = q.index;
    r.t_p_s = 1.0 * i;
    r.t_s_s = 5.0;
    r.t_d_s = (s == Strategy::gpr           ? 15.0
               : s == Strategy::baseline    ? 45.0 + i
               : s == Strategy::gpr_no_pour ? 25.0
                                            : 10.0);
    r.t_o_s = r.t_p_s + r.t_s_s + r.t_d_s;
    r.tolerance_mg = 1.0;
    r.within_tolerance = !(q.index == 2 && s == Strategy::gpr);
    r.error_mg = r.within_tolerance ? 0.5 : 1.5;
    r.dispensed_mg = q.target_mg + r.error_mg;
    if (truth)
      r.true_dispensed_mg =
          q.index == 1 && s == Strategy::baseline ? q.target_mg + 1.3 : r.dispensed_mg - 0.2;
    return r;
  }
  bool truth = false;
  std::mutex mutex;
  struct Call {
    int index;
    Strategy strategy;
    std::uint64_t seed;
  };
  std::vector<Call> calls;
};

std::vector<BenchRequest> three() {
  return {{1, 50, 2000, 11}, {2, 30, 1000, 12}, {3, 90, 2500, 13}};
}

}  // namespace

TEST(Bench, RunsEveryRequestStrategyAndSeedInOrder) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline};
  o.seeds = 2;
  o.seed_stride = 100;
  std::vector<std::pair<int, int>> progress;
  const auto report = run_bench(runner, three(), o, [&](int done, int total, const BenchRow&) {
    progress.emplace_back(done, total);
  });
  // Each strategy's runs in the suite's order (its lane), one strategy after the other.
  ASSERT_EQ(runner.calls.size(), 12u);
  EXPECT_EQ(runner.calls[0].index, 1);
  EXPECT_EQ(runner.calls[0].strategy, Strategy::gpr);
  EXPECT_EQ(runner.calls[0].seed, 11u);
  EXPECT_EQ(runner.calls[1].seed, 111u);
  EXPECT_EQ(runner.calls[2].index, 2);
  EXPECT_EQ(runner.calls[6].strategy, Strategy::baseline);
  EXPECT_EQ(runner.calls[6].seed, 11u);  // both strategies on the same world
  // The rows in the suite's order: request, seed, strategy.
  EXPECT_EQ(report.rows[0].strategy, Strategy::gpr);
  EXPECT_EQ(report.rows[1].strategy, Strategy::baseline);
  EXPECT_EQ(report.rows[1].seed, 11u);
  EXPECT_EQ(report.rows[2].seed, 111u);
  EXPECT_EQ(report.rows[4].request.index, 2);
  ASSERT_EQ(report.rows.size(), 12u);
  ASSERT_EQ(progress.size(), 13u);
  EXPECT_EQ(progress.front(), std::make_pair(0, 12));
  EXPECT_EQ(progress.back(), std::make_pair(12, 12));
}

TEST(Bench, SummariesImprovementAndOracleRatio) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline, Strategy::oracle};
  const auto r = run_bench(runner, three(), o);
  const auto& g = r.summary.at(Strategy::gpr);
  EXPECT_EQ(g.runs, 3);
  EXPECT_EQ(g.completed, 3);
  EXPECT_NEAR(g.within_tolerance_rate, 2.0 / 3.0, 1e-12);
  // gpr t_o = 20 + i for i = 1..3: 21, 22, 23
  EXPECT_DOUBLE_EQ(g.mean_t_o_s, 22.0);
  EXPECT_DOUBLE_EQ(g.median_t_o_s, 22.0);
  EXPECT_DOUBLE_EQ(g.mean_t_p_s, 2.0);
  EXPECT_DOUBLE_EQ(g.mean_t_s_s, 5.0);
  EXPECT_DOUBLE_EQ(g.mean_t_d_s, 15.0);
  const auto& b = r.summary.at(Strategy::baseline);
  EXPECT_EQ(b.runs, 3);
  EXPECT_EQ(b.completed, 2);  // request 3 failed: a miss, and no time
  EXPECT_NEAR(b.within_tolerance_rate, 2.0 / 3.0, 1e-12);
  // baseline t_o = 2 i + 50 for i = 1, 2: 52, 54
  EXPECT_DOUBLE_EQ(b.mean_t_o_s, 53.0);
  EXPECT_DOUBLE_EQ(b.median_t_o_s, 53.0);
  ASSERT_TRUE(r.improvement_vs_baseline.has_value());
  EXPECT_NEAR(*r.improvement_vs_baseline, (53.0 - 22.0) / 53.0, 1e-12);
  // oracle t_o = 15 + i: 16, 17, 18
  ASSERT_TRUE(r.ratio_to_oracle.has_value());
  EXPECT_NEAR(*r.ratio_to_oracle, 22.0 / 17.0, 1e-12);
  ASSERT_TRUE(request_improvement(r, 1).has_value());
  EXPECT_NEAR(*request_improvement(r, 1), (52.0 - 21.0) / 52.0, 1e-12);
  EXPECT_FALSE(request_improvement(r, 3).has_value());
}

TEST(Bench, WithoutBaselineOrOracleThereIsNoImprovementOrRatio) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr};
  const auto r = run_bench(runner, three(), o);
  EXPECT_FALSE(r.improvement_vs_baseline);
  EXPECT_FALSE(r.ratio_to_oracle);
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_TRUE(j["improvement_vs_baseline"].is_null());
  EXPECT_TRUE(j["ratio_to_oracle"].is_null());
}

TEST(Bench, JsonHasExactlyTheDocumentedKeys) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline};
  const auto r = run_bench(runner, three(), o);
  const auto j = nlohmann::json::parse(to_json(r));
  std::set<std::string> top;
  for (const auto& [k, v] : j.items()) top.insert(k);
  EXPECT_EQ(top, (std::set<std::string>{"strategies", "improvement_vs", "strongest_baseline",
                                        "improvement_vs_strongest", "improvement_vs_baseline",
                                        "ratio_to_oracle", "requests"}));
  for (const char* s : {"gpr", "baseline"}) {
    std::set<std::string> keys;
    for (const auto& [k, v] : j["strategies"][s].items()) keys.insert(k);
    EXPECT_EQ(keys, (std::set<std::string>{
                        "runs", "completed", "scored_by", "within_tolerance_rate",
                        "mean_abs_error_mg", "max_abs_error_mg", "scale_within_tolerance_rate",
                        "scale_mean_abs_error_mg", "scale_max_abs_error_mg", "mean_t_o_s",
                        "median_t_o_s", "mean_t_p_s", "mean_t_s_s", "mean_t_d_s"}));
  }
  EXPECT_EQ(j["strongest_baseline"], "baseline");
  EXPECT_NEAR(j["improvement_vs"]["baseline"].get<double>(), 31.0 / 53.0, 1e-12);
  EXPECT_DOUBLE_EQ(j["strategies"]["baseline"]["mean_t_o_s"].get<double>(), 53.0);
  EXPECT_NEAR(j["improvement_vs_baseline"].get<double>(), 31.0 / 53.0, 1e-12);
  ASSERT_EQ(j["requests"].size(), 6u);
  const auto& failed = j["requests"][5];
  EXPECT_EQ(failed["request"], 3);
  EXPECT_EQ(failed["strategy"], "baseline");
  EXPECT_FALSE(failed["completed"].get<bool>());
  EXPECT_FALSE(failed["within_tolerance"].get<bool>());
  EXPECT_EQ(failed["message"], "scoops ran out");
  const auto& ok = j["requests"][0];
  EXPECT_DOUBLE_EQ(ok["t_o_s"].get<double>(), 21.0);
  EXPECT_DOUBLE_EQ(ok["target_mg"].get<double>(), 50.0);
  EXPECT_EQ(ok["seed"], 11);
}

TEST(Bench, TextShowsRowsSummaryAndImprovement) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline};
  const std::string t = to_text(run_bench(runner, three(), o));
  EXPECT_NE(t.find("FAILED: scoops ran out"), std::string::npos) << t;
  EXPECT_NE(t.find("improvement of gpr over baseline"), std::string::npos);
  EXPECT_NE(t.find("58.5 %"), std::string::npos) << t;  // 31 / 53
  EXPECT_NE(t.find("NO"), std::string::npos);           // the gpr miss of request 2
  // Request 3's baseline failed: paired on requests 1 and 2, gpr 21.5 s, baseline 53 s.
  EXPECT_NE(t.find("paired on the 2 runs both completed: gpr mean t_o 21.5 s, baseline 53.0 s, "
                   "improvement 59.4 %"),
            std::string::npos)
      << t;
}

TEST(Bench, AccuracyIsScoredByTheTruthWithTheScalesViewBeside) {
  ScriptedRunner runner;
  runner.truth = true;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline};
  const auto r = run_bench(runner, three(), o);
  const auto& b = r.summary.at(Strategy::baseline);
  EXPECT_EQ(b.scored_by, "truth");
  // The scale said requests 1 and 2 landed (+0.5 mg); the truth of request 1 is +1.3 mg.
  EXPECT_NEAR(b.scale_within_tolerance_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(b.within_tolerance_rate, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(b.max_abs_error_mg, 1.3, 1e-9);
  EXPECT_NEAR(b.mean_abs_error_mg, (1.3 + 0.3) / 2.0, 1e-9);
  EXPECT_NEAR(b.scale_max_abs_error_mg, 0.5, 1e-12);
  // gpr's request 2: the scale +1.5 mg, the truth +1.3 mg: a miss either way.
  const auto& g = r.summary.at(Strategy::gpr);
  EXPECT_NEAR(g.within_tolerance_rate, 2.0 / 3.0, 1e-12);
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_FALSE(j["requests"][1]["within_tolerance"].get<bool>());  // baseline, request 1
  EXPECT_TRUE(j["requests"][1]["scale_within_tolerance"].get<bool>());
  EXPECT_NEAR(j["requests"][1]["true_error_mg"].get<double>(), 1.3, 1e-9);
  // Without truth the scale scores, and says so.
  ScriptedRunner plain;
  const auto p = run_bench(plain, three(), o);
  EXPECT_EQ(p.summary.at(Strategy::baseline).scored_by, "scale");
  EXPECT_NEAR(p.summary.at(Strategy::baseline).within_tolerance_rate, 2.0 / 3.0, 1e-12);
}

TEST(Bench, ImprovementAgainstEachComparisonAndTheStrongest) {
  ScriptedRunner runner;
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline, Strategy::gpr_no_pour, Strategy::oracle};
  const auto r = run_bench(runner, three(), o);
  // gpr 22 s; baseline 53 s (two completed); gpr-no-pour t_o = i + 5 + 25: 32 s.
  ASSERT_EQ(r.improvement_vs.size(), 2u);  // the oracle is not a comparison
  EXPECT_NEAR(r.improvement_vs.at(Strategy::baseline), 31.0 / 53.0, 1e-12);
  EXPECT_NEAR(r.improvement_vs.at(Strategy::gpr_no_pour), 10.0 / 32.0, 1e-12);
  ASSERT_TRUE(r.strongest_comparison.has_value());
  EXPECT_EQ(*r.strongest_comparison, Strategy::gpr_no_pour);
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_EQ(j["strongest_baseline"], "gpr-no-pour");
  EXPECT_NEAR(j["improvement_vs_strongest"].get<double>(), 10.0 / 32.0, 1e-12);
  EXPECT_NEAR(j["improvement_vs"]["gpr-no-pour"].get<double>(), 10.0 / 32.0, 1e-12);
  const std::string t = to_text(r);
  EXPECT_NE(t.find("improvement of gpr over gpr-no-pour (t_gpr-no-pour - t_gpr) / t_gpr-no-pour: "
                   "31.2 % (the strongest comparison)"),
            std::string::npos)
      << t;
}

TEST(Bench, StrategiesOnSeveralThreadsGiveTheSameRows) {
  BenchOptions o;
  o.strategies = {Strategy::gpr, Strategy::baseline, Strategy::gpr_no_pour, Strategy::oracle};
  o.seeds = 2;
  ScriptedRunner one, two;
  const auto a = run_bench(one, three(), o);
  o.jobs = 2;
  const auto b = run_bench(two, three(), o);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    EXPECT_EQ(a.rows[i].strategy, b.rows[i].strategy);
    EXPECT_EQ(a.rows[i].seed, b.rows[i].seed);
    EXPECT_EQ(a.rows[i].completed, b.rows[i].completed);
    EXPECT_DOUBLE_EQ(a.rows[i].result.t_o_s, b.rows[i].result.t_o_s);
  }
  EXPECT_EQ(two.calls.size(), one.calls.size());
  o.jobs = 0;
  EXPECT_THROW((void)run_bench(one, three(), o), UsageError);
}

TEST(Bench, RejectsBadOptions) {
  ScriptedRunner runner;
  BenchOptions o;
  EXPECT_THROW((void)run_bench(runner, {}, o), UsageError);
  o.seeds = 0;
  EXPECT_THROW((void)run_bench(runner, three(), o), UsageError);
  o.seeds = 1;
  o.strategies = {};
  EXPECT_THROW((void)run_bench(runner, three(), o), UsageError);
  o.strategies = {Strategy::gpr, Strategy::gpr};
  EXPECT_THROW((void)run_bench(runner, three(), o), UsageError);
  EXPECT_TRUE(runner.calls.empty());
}

TEST(Bench, ParseStrategies) {
  EXPECT_EQ(parse_strategies("gpr,baseline,oracle"),
            (std::vector<Strategy>{Strategy::gpr, Strategy::baseline, Strategy::oracle}));
  EXPECT_EQ(parse_strategies("oracle"), (std::vector<Strategy>{Strategy::oracle}));
  EXPECT_THROW((void)parse_strategies(""), UsageError);
  EXPECT_THROW((void)parse_strategies("gpr,,baseline"), UsageError);
  EXPECT_THROW((void)parse_strategies("gpr,gpr"), UsageError);
  EXPECT_THROW((void)parse_strategies("gpr,magic"), UsageError);
  EXPECT_EQ(parse_strategies("all").size(), 5u);
  EXPECT_EQ(parse_strategies("baseline-saturate,gpr-no-pour"),
            (std::vector<Strategy>{Strategy::baseline_saturate, Strategy::gpr_no_pour}));
}

TEST(ProgressBar, RendersTheFraction) {
  EXPECT_EQ(ProgressBar::render(0, 4, "x", 8), "[........] 0/4 x");
  EXPECT_EQ(ProgressBar::render(2, 4, "req 3", 8), "[####....] 2/4 req 3");
  EXPECT_EQ(ProgressBar::render(4, 4, "", 8), "[########] 4/4 ");
  EXPECT_EQ(ProgressBar::render(9, 4, "", 4), "[####] 4/4 ");
}
