// The generated tables: read from a results directory, put between their markers, and a
// changed figure or a run of another commit noticed.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "fake_backends.hpp"
#include "granular/common/errors.hpp"
#include "granular/eval/results_tables.hpp"

using namespace granular::eval;
using evalfake::TempPath;

namespace {

nlohmann::json bench(double gpr_t_o, double baseline_t_o, double gpr_within) {
  return {
      {"inputs",
       {{"suite", "paper"},
        {"material", ""},
        {"material_name", "silica_sand_70mesh"},
        {"mismatches", nlohmann::json::array()}}},
      {"strategies",
       {{"gpr", {{"runs", 10}, {"within_tolerance_rate", gpr_within}, {"mean_t_o_s", gpr_t_o}}},
        {"baseline", {{"runs", 10}, {"within_tolerance_rate", 1.0}, {"mean_t_o_s", baseline_t_o}}},
        {"oracle", {{"runs", 10}, {"within_tolerance_rate", 1.0}, {"mean_t_o_s", 30.0}}}}},
      {"improvement_vs", {{"baseline", (baseline_t_o - gpr_t_o) / baseline_t_o}}},
      {"strongest_baseline", "baseline"},
      {"improvement_vs_strongest", (baseline_t_o - gpr_t_o) / baseline_t_o},
      {"ratio_to_oracle", gpr_t_o / 30.0},
  };
}

void write_run(const std::filesystem::path& dir, const nlohmann::json& j,
               const std::string& commit) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bench.json") << j.dump(2);
  std::ofstream(dir / "command.txt")
      << "commit:  " << commit << " (subject)\ncommand: granular bench\n";
}

}  // namespace

TEST(ResultsTables, TablesComeFromTheRunsAndAChangedFigureShows) {
  TempPath root("results");
  write_run(root.path / "paper", bench(36.0, 120.0, 1.0), "abc123");
  const auto sections = render_result_tables(load_results(root.path));
  const std::string& headline = sections.at("headline");
  EXPECT_NE(headline.find("| paper suite, silica_sand_70mesh | 10 | 100.0 % | 36.0 s | baseline | "
                          "120.0 s | 70.0 % | 1.20 |"),
            std::string::npos)
      << headline;
  EXPECT_NE(headline.find("commit abc123"), std::string::npos);
  const std::string& goals = sections.at("goals");
  EXPECT_NE(goals.find("| gpr mean t_o under 40 s on the paper suite | 36.0 s | yes |"),
            std::string::npos)
      << goals;
  const std::string doc =
      "# Results\n<!-- results:headline begin (generated) -->\nold\n"
      "<!-- results:headline end -->\ntail\n";
  const std::string updated = replace_sections(doc, sections, "README.md");
  EXPECT_NE(updated.find(headline), std::string::npos);
  EXPECT_EQ(updated.find("old"), std::string::npos);
  EXPECT_EQ(replace_sections(updated, sections, "README.md"), updated);  // stable
  // A figure of the run changes: the tables no longer match.
  write_run(root.path / "paper", bench(44.0, 120.0, 0.9), "abc123");
  const auto changed = render_result_tables(load_results(root.path));
  EXPECT_NE(replace_sections(updated, changed, "README.md"), updated);
  EXPECT_NE(changed.at("goals").find("| 44.0 s | no |"), std::string::npos) << changed.at("goals");
}

TEST(ResultsTables, ThinRunsCarryTheirGoals) {
  TempPath root("results");
  nlohmann::json j = bench(80.0, 120.0, 1.0);
  j["inputs"]["suite"] = "thin:50";
  j["requests"] = nlohmann::json::array({{{"strategy", "gpr"}, {"t_o_s", 60.0}},
                                         {{"strategy", "gpr"}, {"t_o_s", 160.5}},
                                         {{"strategy", "baseline"}, {"t_o_s", 300.0}}});
  write_run(root.path / "thin-50", j, "abc123");
  const std::string goals = render_result_tables(load_results(root.path)).at("goals");
  EXPECT_NE(goals.find("| gpr mean t_o under 75 s on thin:50 | 80.0 s | no |"), std::string::npos)
      << goals;
  EXPECT_NE(goals.find("| no gpr request over 150 s on thin:50 | slowest 160.5 s | no |"),
            std::string::npos)
      << goals;
}

TEST(ResultsTables, RunsOfDifferentCommitsAreNamedWithTheirCommitAndBrokenMarkersRefused) {
  TempPath root("results");
  write_run(root.path / "a", bench(36.0, 120.0, 1.0), "abc123");
  write_run(root.path / "b", bench(36.0, 120.0, 1.0), "def456");
  const auto mixed = render_result_tables(load_results(root.path));
  EXPECT_NE(mixed.at("headline").find("commit abc123: a; commit def456: b."), std::string::npos)
      << mixed.at("headline");
  EXPECT_NE(mixed.at("runs").find("(`docs/results/b/`, commit def456)"), std::string::npos)
      << mixed.at("runs");
  const std::map<std::string, std::string> sections{{"headline", "x\n"}};
  EXPECT_THROW((void)replace_sections("<!-- results:headline begin x -->\nno end\n", sections, "f"),
               granular::UsageError);
  EXPECT_THROW((void)replace_sections("<!-- results:other begin x -->\n<!-- results:other end -->",
                                      sections, "f"),
               granular::UsageError);
  std::filesystem::create_directories(root.path / "c");
  std::ofstream(root.path / "c" / "bench.json") << "{\"strategies\": {}}";
  std::ofstream(root.path / "c" / "command.txt") << "commit: abc123\n";
  EXPECT_THROW((void)load_results(root.path), granular::UsageError);  // no inputs
}

// A queue run (queue.json: what `granular bench --suite queue:N --json` prints) is tabled
// apart from the strategy runs, and a run without its throughput figure is refused.
TEST(ResultsTables, QueueRunsAreTabledWithTheirThroughput) {
  TempPath root("results");
  write_run(root.path / "paper", bench(36.0, 120.0, 1.0), "abc123");
  const auto q = root.path / "queue-20";
  std::filesystem::create_directories(q);
  std::ofstream(q / "queue.json") << nlohmann::json{
      {"doses", 20},
      {"source_mg", 4512.0},
      {"within_tolerance_by_truth", 19},
      {"within_tolerance_by_scale", 20},
      {"doses_per_hour", 49.25},
      {"cell_s", 1462.0},
      {"records_verified", true}}.dump();
  std::ofstream(q / "command.txt") << "commit:  def456 (subject)\n";
  const ResultSet set = load_results(root.path);
  ASSERT_EQ(set.runs.size(), 1U) << "a queue run is not a strategy run";
  ASSERT_EQ(set.queues.size(), 1U);
  const std::string& table = render_result_tables(set).at("queue");
  EXPECT_NE(table.find(
                "| queue-20 | def456 | 4512 mg | 20 | 19 of 20 | 20 of 20 | 49.2 | 73.1 s | yes |"),
            std::string::npos)
      << table;
  std::ofstream(q / "queue.json") << nlohmann::json{{"doses", 20}}.dump();
  EXPECT_THROW((void)load_results(root.path), granular::UsageError);
}

// The goals past the paper come from their own runs: +/-0.5 mg beside the same suite at
// +/-1 mg, the small suite, the scoop model's held-out check and the paper's inputs, and a
// transfer run's goals; a goal whose run is missing says so.
TEST(ResultsTables, BeyondThePaperGoalsComeFromTheirRuns) {
  TempPath root("results");
  nlohmann::json standard = bench(40.0, 120.0, 1.0);
  standard["inputs"]["tolerance_mg"] = 1.0;
  standard["inputs"]["scoop_model"] = "seen";
  standard["inputs"]["scoop_model_checks"] =
      nlohmann::json::array({{{"scoop_model", "seen"}, {"rmse_mg", 25.0}},
                             {{"scoop_model", "paper"}, {"rmse_mg", 40.0}}});
  standard["strategies"]["gpr"]["mean_t_s_s"] = 14.0;
  write_run(root.path / "paper", standard, "abc123");
  {
    const std::string beyond = render_result_tables(load_results(root.path)).at("beyond");
    EXPECT_NE(beyond.find("| gpr 100 % within +/-0.5 mg by truth | no run committed | no |"),
              std::string::npos)
        << beyond;
    EXPECT_NE(beyond.find("held-out RMSE at most 20 mg, paper suite | 25.0 mg | no |"),
              std::string::npos)
        << beyond;
  }
  nlohmann::json tight = bench(48.0, 120.0, 1.0);
  tight["inputs"]["tolerance_mg"] = 0.5;
  write_run(root.path / "tol05-paper", tight, "abc123");
  nlohmann::json small = bench(30.0, 120.0, 0.99);
  small["inputs"]["suite"] = "small:100";
  small["inputs"]["tolerance_mg"] = 0.5;
  write_run(root.path / "small-100", small, "abc123");
  nlohmann::json paper_model = bench(40.0, 120.0, 1.0);
  paper_model["inputs"]["scoop_model"] = "paper";
  paper_model["strategies"]["gpr"]["mean_t_s_s"] = 20.0;
  write_run(root.path / "paper-scoop-paper", paper_model, "abc123");
  const auto t = root.path / "transfer-20";
  std::filesystem::create_directories(t);
  std::ofstream(t / "transfer.json") << nlohmann::json{
      {"requests", 20},
      {"arms", nlohmann::json::array()},
      {"goals", nlohmann::json::array(
                    {{{"material", "glass_beads_fine"},
                      {"within_tolerance_rate_20_transfer", 1.0},
                      {"t_o_ratio_to_100_plain", 1.1},
                      {"met", true}}})}}.dump();
  std::ofstream(t / "command.txt") << "commit:  abc123 (subject)\n";
  const ResultSet set = load_results(root.path);
  ASSERT_EQ(set.transfers.size(), 1u);
  const auto sections = render_result_tables(set);
  const std::string& beyond = sections.at("beyond");
  EXPECT_NE(beyond.find("| gpr 100 % within +/-0.5 mg by truth, paper | 100.0 % | yes |"),
            std::string::npos)
      << beyond;
  EXPECT_NE(beyond.find("at most 1.3x that at +/-1 mg, paper | 48.0 s against 40.0 s (1.20x) | "
                        "yes |"),
            std::string::npos)
      << beyond;
  EXPECT_NE(beyond.find("on small:100 (5-20 mg) | 99.0 % | no |"), std::string::npos) << beyond;
  EXPECT_NE(beyond.find("| gpr mean t_o under 40 s on small:100 at +/-0.5 mg | 30.0 s | yes |"),
            std::string::npos)
      << beyond;
  EXPECT_NE(beyond.find("paper suite | 14.0 s against 20.0 s (30.0 % lower) | yes |"),
            std::string::npos)
      << beyond;
  EXPECT_NE(beyond.find("| glass_beads_fine held out, after 20 cycles with transfer"),
            std::string::npos)
      << beyond;
  EXPECT_NE(beyond.find("| 100.0 % within, 1.10x | yes |"), std::string::npos) << beyond;
  // The headline keeps to the paper's tolerance and the default scoop model.
  EXPECT_EQ(sections.at("headline").find("+/-0.5"), std::string::npos) << sections.at("headline");
  EXPECT_EQ(sections.at("headline").find("paper's scoop model"), std::string::npos);
}

// bench_gpr's comparison with scikit-learn is tabled from its committed JSON, and the batch
// prediction goal read from it.
TEST(ResultsTables, TheGprComparisonIsTabledAndItsBatchGoalRead) {
  TempPath root("results");
  write_run(root.path / "paper", bench(36.0, 120.0, 1.0), "abc123");
  const auto g = root.path / "gpr-predict";
  std::filesystem::create_directories(g);
  std::ofstream(g / "comparison.json") << nlohmann::json{
      {"operations",
       nlohmann::json::array(
           {{{"name", "predict_batch_per_point/n=100"},
             {"ours_wall_s", 2.0e-6},
             {"ours_cpu_s", 1.0e-6},
             {"sklearn_wall_s", 3.0e-6},
             {"sklearn_cpu_s", 2.5e-6},
             {"ratio_wall", 1.5},
             {"ratio_cpu", 2.5}}})}}.dump();
  std::ofstream(g / "command.txt") << "commit:  fed789 (subject)\n";
  const auto sections = render_result_tables(load_results(root.path));
  EXPECT_NE(sections.at("gpr-predict")
                .find("| predict_batch_per_point/n=100 | 2.00 us / 1.00 us | 3.00 us / 2.50 us | "
                      "2.5x |"),
            std::string::npos)
      << sections.at("gpr-predict");
  EXPECT_NE(sections.at("gpr-predict").find("commit fed789"), std::string::npos);
  EXPECT_NE(sections.at("beyond").find("at least 2x scikit-learn per point (CPU) | 2.5x | yes |"),
            std::string::npos)
      << sections.at("beyond");
}
