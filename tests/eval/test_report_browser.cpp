// report.html as a person sees it: rendered by headless Chromium (Debian's `chromium`),
// the DOM it builds must hold every figure with its drawn content, and a screenshot must
// be produced. Skips only when chromium is not installed.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "granular/eval/report.hpp"

using namespace granular::eval;
namespace fs = std::filesystem;

namespace {

std::string chromium_path() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (::access(p, X_OK) == 0) return p;
  return {};
}

std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  ::pclose(pipe);
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

/// A report from synthetic bench rows and model points (the bench itself is tested elsewhere).
std::string synthetic_report() {
  BenchReport r;
  r.strategies = {Strategy::gpr, Strategy::baseline};
  for (int i = 1; i <= 3; ++i) {
    for (Strategy s : r.strategies) {
      BenchRow row;
      row.request = {i, 40.0 * i, 2000, static_cast<std::uint64_t>(i)};
      row.strategy = s;
      row.completed = true;
      row.result.t_p_s = 5;
      row.result.t_s_s = 8;
      row.result.t_d_s = s == Strategy::gpr ? 10.0 : 40.0 + i;
      row.result.t_o_s = row.result.t_p_s + row.result.t_s_s + row.result.t_d_s;
      row.result.within_tolerance = true;
      row.result.dispensed_mg = 40.0 * i + 0.3;
      row.result.error_mg = 0.3;
      r.rows.push_back(row);
    }
  }
  summarise(r);
  ModelEvaluation ev;
  for (int i = 0; i < 12; ++i) {
    ev.scoop.push_back({20.0 + 10 * i, 22.0 + 9.5 * i, 4.0});
    ev.pour.push_back({10.0 + 5 * i, 9.0 + 5.2 * i, 1.5});
  }
  for (int n : {10, 20, 40, 60}) ev.curve.push_back({n, 30.0 / n * 10, 8.0 / n * 10, 5, 2});
  ev.scoop_training = ev.pour_training = 60;
  ev.held_out = "synthetic";
  ReportInputs in;
  in.suite_name = "paper";
  in.cell.name = "simulated";
  in.cell.material.name = "silica_sand";
  in.cell.tolerance_mg = 1;
  in.paper_suite = true;
  return render_report_html(r, ev, in);
}

}  // namespace

TEST(ReportBrowser, ChromiumRendersEveryFigure) {
  const std::string chromium = chromium_path();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (Debian package chromium)";
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("granular-report-browser-{}", ::getpid());
  fs::create_directories(dir);
  write_file_atomically(dir / "report.html", synthetic_report());
  const std::string flags = fmt::format(
      "--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run "
      "--user-data-dir={} ",
      (dir / "profile").string());
  const std::string dom = run(fmt::format("'{}' {} --dump-dom 'file://{}' 2>/dev/null", chromium,
                                          flags, (dir / "report.html").string()));
  ASSERT_FALSE(dom.empty()) << "chromium printed no DOM";
  for (const char* id : {"fig10-scoop", "fig10-pour", "fig11", "learning-curve"}) {
    const auto at = dom.find(fmt::format("id=\"{}\"", id));
    ASSERT_NE(at, std::string::npos) << id;
    const auto end = dom.find("</svg>", at);
    ASSERT_NE(end, std::string::npos) << id;
    const std::string figure = dom.substr(at, end - at);
    if (std::string(id) == "fig11")
      EXPECT_EQ(count(figure, "class=\"bar\""), 6u);
    else if (std::string(id) == "learning-curve")
      EXPECT_EQ(count(figure, "class=\"curve\""), 2u);
    else
      EXPECT_EQ(count(figure, "class=\"point\""), 12u) << id;
  }
  EXPECT_NE(dom.find("id=\"table3\""), std::string::npos);
  const fs::path png = dir / "report.png";
  run(fmt::format("'{}' {} --window-size=1280,2400 --screenshot='{}' 'file://{}' >/dev/null 2>&1",
                  chromium, flags, png.string(), (dir / "report.html").string()));
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 20000u);  // a blank page compresses to a few kB
  std::error_code ec;
  fs::remove_all(dir, ec);
}
