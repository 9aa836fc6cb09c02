// The report: model evaluation on a store, the HTML with its figures, atomic writes.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "fake_backends.hpp"
#include "granular/eval/report.hpp"
#include "granular/eval/simulated_runner.hpp"
#include "granular/eval/svg.hpp"

using namespace granular::eval;
using evalfake::Backends;
using evalfake::TempPath;

namespace {

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

/// A bench on the fake cell: training, then two requests with gpr and baseline.
struct SmallBench {
  SmallBench() : store("store.sqlite") {
    SimulatedRunnerOptions o;
    o.store_path = store.path;
    o.train_trials = 12;
    runner = std::make_unique<SimulatedRunner>(fake.b, o);
    runner->prepare({Strategy::gpr, Strategy::baseline});
    BenchOptions bo;
    report = run_bench(*runner, {{1, 50, 2086, 1}, {2, 30, 1035, 2}}, bo);
  }
  Backends fake;
  TempPath store;
  std::unique_ptr<SimulatedRunner> runner;
  BenchReport report;
};

}  // namespace

TEST(ModelEvaluation, HoldsOutTheBenchTrialsAndBuildsALearningCurve) {
  SmallBench bench;
  // gpr's own store: the training trials, then gpr's runs' trials.
  const granular::store::TrialStore& store = *bench.runner->lane_store(Strategy::gpr);
  const std::size_t trials_before = store.all_trials().size();
  const auto ev = evaluate_models(store, bench.runner->cell(), bench.fake.b.make_models);
  EXPECT_EQ(store.all_trials().size(), trials_before);  // nothing written to it
  EXPECT_GE(ev.scoop_training, 12);
  EXPECT_FALSE(ev.scoop.empty());
  for (const auto& p : ev.scoop) {
    EXPECT_GT(p.sd_mg, 0);
    EXPECT_GE(p.actual_mg, 0);
  }
  ASSERT_FALSE(ev.curve.empty());
  EXPECT_EQ(ev.curve.front().training_trials, 8);
  for (std::size_t i = 1; i < ev.curve.size(); ++i)
    EXPECT_GT(ev.curve[i].training_trials, ev.curve[i - 1].training_trials);
  // The curve's pool: the first three quarters of all the store's scoop (or pour) trials.
  const auto all_scoops = store.trials(granular::store::TrialKind::scoop, bench.runner->cell().name,
                                       bench.runner->cell().material.name);
  const std::size_t pool = all_scoops.size() - all_scoops.size() / 4;
  EXPECT_GE(static_cast<std::size_t>(ev.curve.back().training_trials), pool);
  for (const auto& p : ev.curve) EXPECT_TRUE(std::isfinite(p.scoop_rmse_mg)) << p.training_trials;
  EXPECT_FALSE(ev.held_out.empty());
  EXPECT_FALSE(ev.curve_held_out.empty());
}

TEST(ModelEvaluation, EmptyStoreGivesAnEmptyEvaluation) {
  Backends fake;
  TempPath store("empty.sqlite");
  granular::store::TrialStore s(store.path);
  const auto ev =
      evaluate_models(s, granular::supervisor::builtin_simulated_cell(), fake.b.make_models);
  EXPECT_TRUE(ev.scoop.empty());
  EXPECT_TRUE(ev.curve.empty());
}

TEST(Report, HtmlHasEveryFigureAndTable3WithThePaperRows) {
  SmallBench bench;
  const auto ev =
      evaluate_models(bench.runner->store(), bench.runner->cell(), bench.fake.b.make_models);
  ReportInputs in;
  in.suite_name = "paper";
  in.cell = bench.runner->cell();
  in.paper_suite = true;
  const std::string html = render_report_html(bench.report, ev, in);
  for (const char* id :
       {"id=\"fig10-scoop\"", "id=\"fig10-pour\"", "id=\"fig11\"", "id=\"learning-curve\"",
        "id=\"table3\"", "id=\"summary\"", "id=\"improvement\""})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_EQ(count(html, "<svg "), 4u);
  EXPECT_EQ(count(html, "class=\"bar\""), 4u);  // 2 requests x 2 strategies
  EXPECT_EQ(count(html, "class=\"errorbar\""), ev.scoop.size() + ev.pour.size());
  EXPECT_EQ(count(html, "<tr class=\"paper\">"), 2u);
  // No external reference: the only URLs are the SVG namespace declarations.
  EXPECT_EQ(count(html, "http"), count(html, "xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
}

TEST(Report, WriteReportWritesThreeFilesAndNoTemporaries) {
  SmallBench bench;
  TempPath dir("out");
  std::filesystem::create_directories(dir.path);
  const auto ev =
      evaluate_models(bench.runner->store(), bench.runner->cell(), bench.fake.b.make_models);
  ReportInputs in;
  in.suite_name = "x.csv";
  in.cell = bench.runner->cell();
  write_report(dir.path, bench.report, ev, in, {{1, 50, 2086, 1}, {2, 30, 1035, 2}});
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path))
    names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"bench.json", "report.html", "suite.csv"}));
  EXPECT_EQ(parse_suite_csv(read(dir.path / "suite.csv"), "suite.csv").size(), 2u);
  EXPECT_NE(read(dir.path / "report.html").find("fig11"), std::string::npos);
}

TEST(Report, WriteFileAtomicallyFailsCleanly) {
  TempPath dir("nodir");
  EXPECT_THROW(write_file_atomically(dir.path / "missing" / "x.html", "x"), granular::UsageError);
  EXPECT_FALSE(std::filesystem::exists(dir.path));
}

TEST(Svg, EscapesTextAndSkipsNaN) {
  EXPECT_EQ(svg::escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  svg::Series s{"n", "#000", {1, std::nan(""), 3}, {1, 2, 3}, {}};
  const std::string out = svg::scatter({"s", "t", "x", "y"}, {s}, true);
  EXPECT_EQ(count(out, "class=\"point\""), 2u);
  EXPECT_EQ(count(out, "class=\"identity\""), 1u);
  EXPECT_EQ(out.find("nan"), std::string::npos);
}
