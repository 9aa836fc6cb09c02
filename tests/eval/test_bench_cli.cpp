// `granular bench` through CLI11 with fake backends: output, --json, --out, error paths.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/cli_runner.hpp"
#include "fake_backends.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/commands.hpp"
#include "granular/eval/seed_streams.hpp"
#include "granular/eval/suite.hpp"

using evalfake::Backends;
using evalfake::TempPath;
using granular::eval::kReplicateStride;
using granular::eval::paper_suite;

namespace {

struct Cli {
  Backends fake;
  std::string run(const std::vector<std::string>& args) {
    return granular::testing::run_cli(
        [this](CLI::App& app) { granular::eval::add_eval_commands(app, fake.b); }, args);
  }
  std::string error_of(const std::vector<std::string>& args) {
    try {
      run(args);
    } catch (const granular::UsageError& e) {
      return e.what();
    }
    return "(no UsageError)";
  }
};

std::string write(const TempPath& p, const std::string& text) {
  std::ofstream(p.path) << text;
  return p.path.string();
}

}  // namespace

TEST(BenchCli, PaperSuiteJsonWithEveryStrategy) {
  Cli cli;
  TempPath store("store.sqlite");
  const auto out = cli.run({"bench", "--suite", "paper", "--strategy", "gpr,baseline,oracle",
                            "--json", "--store", store.path.string(), "--train-trials", "6"});
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["requests"].size(), 30u);
  EXPECT_TRUE(j["strategies"].contains("oracle"));
  EXPECT_TRUE(j["improvement_vs_baseline"].is_number());
  EXPECT_TRUE(j["ratio_to_oracle"].is_number());
  // A fresh world per run: the training cycles, one probe, then 30 dispenses.
  ASSERT_GE(cli.fake.opened.size(), 30u);
  const auto& last = cli.fake.opened.back();
  EXPECT_DOUBLE_EQ(last.container_mg, 3004);  // request 10 of Table 3
  EXPECT_EQ(last.seed, paper_suite()[9].seed);
}

TEST(BenchCli, CsvSuiteSeedsAndTextTables) {
  Cli cli;
  TempPath suite("suite.csv"), store("store.sqlite");
  write(suite, "target_mg,container_mg,seed\n40,2000,5\n120,3000,6\n");
  const auto out =
      cli.run({"bench", "--suite", suite.path.string(), "--strategy", "baseline", "--seeds", "3",
               "--store", store.path.string(), "--train-trials", "12"});
  EXPECT_NE(out.find("baseline"), std::string::npos);
  EXPECT_NE(out.find("mean t_o"), std::string::npos);
  // The probe, 12 training cycles (the baseline learns its timing from the store too), then
  // 2 requests x 3 seeds, the replicates kReplicateStride apart.
  ASSERT_EQ(cli.fake.opened.size(), 1u + 12u + 6u);
  EXPECT_EQ(cli.fake.opened[13].seed, 5u);
  EXPECT_EQ(cli.fake.opened[14].seed, 5u + kReplicateStride);
  EXPECT_EQ(cli.fake.models_made, 1);  // the training check; the baseline's lane has none
}

TEST(BenchCli, OutWritesTheReportAndTheStoreBesideIt) {
  Cli cli;
  TempPath dir("out");
  const auto out = cli.run(
      {"bench", "--suite", "random:3:2", "--out", dir.path.string(), "--train-trials", "10"});
  EXPECT_NE(out.find("report.html"), std::string::npos);
  for (const char* f : {"report.html", "bench.json", "suite.csv", "bench-store.sqlite"})
    EXPECT_TRUE(std::filesystem::exists(dir.path / f)) << f;
}

TEST(BenchCli, BadInputIsAUsageErrorNamingIt) {
  Cli cli;
  TempPath suite("bad.csv"), store("store.sqlite"), cell("hw.yaml");
  EXPECT_NE(cli.error_of({"bench"}).find("--suite is required"), std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--mismatch", "gravity"}).find("gravity"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--jobs", "0"}).find("--jobs 0"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--baseline-pile-score", "11"})
                .find("--baseline-pile-score 11"),
            std::string::npos);
  EXPECT_THROW(cli.run({"bench", "--suite", "paper", "--seeds", "x"}),
               granular::testing::CliParseError);
  write(suite, "target_mg,container_mg,seed\n40,lots,5\n");
  EXPECT_NE(cli.error_of({"bench", "--suite", suite.path.string()})
                .find("line 2 column 2 (container_mg)"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--strategy", "gpr,fast"}).find("fast"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--seeds", "0"}).find("--seeds 0"),
            std::string::npos);
  write(suite, "target_mg,container_mg,seed\n400,2000,5\n");
  EXPECT_NE(cli.error_of({"bench", "--suite", suite.path.string()})
                .find("request 1: target 400 mg is outside"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--material", "unobtainium", "--store",
                          store.path.string()})
                .find("unobtainium"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--cell", "/nonexistent.yaml"})
                .find("/nonexistent.yaml"),
            std::string::npos);
  for (const char* bad : {"0.1", "5.5", "-1", "nan"})
    EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--tolerance-mg", bad, "--store",
                            store.path.string()})
                  .find(std::string("--tolerance-mg ")),
              std::string::npos)
        << bad;
  EXPECT_NE(
      cli.error_of({"bench", "--suite", "queue:3", "--tolerance-mg", "0.5"}).find("--tolerance-mg"),
      std::string::npos);
  // The queue's source must hold its doses and the reserve; other suites have no such source.
  EXPECT_NE(cli.error_of({"bench", "--suite", "queue:3", "--source-mg", "100", "--store",
                          store.path.string()})
                .find("--source-mg 100.0: the queue's 3 doses take"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "paper", "--source-mg", "5000"})
                .find("--source-mg applies to the queue suite only"),
            std::string::npos);
  // The transfer bench runs gpr on every preset: options that choose otherwise are refused.
  EXPECT_NE(cli.error_of({"bench", "--suite", "transfer:3", "--material", "coarse_salt"})
                .find("--suite transfer:N runs gpr on every material preset"),
            std::string::npos);
  EXPECT_NE(cli.error_of({"bench", "--suite", "transfer:0"}).find("N must be 1..1000"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(store.path));  // nothing written for refused input
}

TEST(BenchCli, TheToleranceReachesEveryRequestAndTheSmallSuiteRuns) {
  Cli cli;
  TempPath store("store-tolerance.sqlite");
  const auto out =
      cli.run({"bench", "--suite", "small:4", "--strategy", "baseline", "--tolerance-mg", "0.5",
               "--json", "--store", store.path.string(), "--train-trials", "6"});
  const auto j = nlohmann::json::parse(out);
  EXPECT_DOUBLE_EQ(j["inputs"]["tolerance_mg"].get<double>(), 0.5);
  ASSERT_EQ(j["requests"].size(), 4u);
  for (const auto& row : j["requests"]) {
    EXPECT_GE(row["target_mg"].get<double>(), 5.0);
    EXPECT_LE(row["target_mg"].get<double>(), 20.0);
    if (row["completed"].get<bool>()) {
      EXPECT_DOUBLE_EQ(row["tolerance_mg"].get<double>(), 0.5);
    }
  }
  // Without the option: the cell's tolerance.
  const auto plain =
      nlohmann::json::parse(cli.run({"bench", "--suite", "paper", "--strategy", "baseline",
                                     "--json", "--store", store.path.string()}));
  EXPECT_DOUBLE_EQ(plain["inputs"]["tolerance_mg"].get<double>(), 1.0);
}
