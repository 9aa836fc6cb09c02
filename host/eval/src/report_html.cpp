#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>

#include "granular/common/errors.hpp"
#include "granular/eval/report.hpp"
#include "granular/eval/svg.hpp"

namespace granular::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* colour(Strategy s) {
  switch (s) {
    case Strategy::gpr:
      return "#1f77b4";
    case Strategy::baseline:
      return "#d62728";
    case Strategy::oracle:
      return "#2ca02c";
  }
  return "#000";
}

std::string num(double x, int decimals) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, decimals) : std::string("&ndash;");
}

/// Mean of a field over the completed rows of one request and strategy.
double mean_of(const BenchReport& r, int index, Strategy s, double DispenseResult::*field) {
  double sum = 0;
  int n = 0;
  for (const auto& row : r.rows)
    if (row.request.index == index && row.strategy == s && row.completed)
      sum += row.result.*field, ++n;
  return n ? sum / n : kNaN;
}

std::vector<BenchRequest> requests_of(const BenchReport& r) {
  std::vector<BenchRequest> out;
  for (const auto& row : r.rows)
    if (out.empty() || out.back().index != row.request.index) out.push_back(row.request);
  return out;
}

std::string summary_table(const BenchReport& r) {
  std::string s =
      "<table id=\"summary\"><tr><th>strategy</th><th>runs</th><th>within &plusmn;tol</th>"
      "<th>mean t<sub>o</sub> (s)</th><th>median t<sub>o</sub> (s)</th><th>mean t<sub>p</sub></th>"
      "<th>mean t<sub>s</sub></th><th>mean t<sub>d</sub></th><th>mean |error| (mg)</th></tr>\n";
  for (Strategy st : r.strategies) {
    const auto& m = r.summary.at(st);
    s += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}&nbsp;%</td><td>{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td><td>{}</td></tr>\n",
        supervisor::to_string(st), m.runs, num(100 * m.within_tolerance_rate, 1),
        num(m.mean_t_o_s, 1), num(m.median_t_o_s, 1), num(m.mean_t_p_s, 1), num(m.mean_t_s_s, 1),
        num(m.mean_t_d_s, 1), num(m.mean_abs_error_mg, 3));
  }
  s += "</table>\n<p>";
  if (r.improvement_vs_baseline)
    s += fmt::format(
        "Improvement of gpr over baseline, (t<sub>baseline</sub> &minus; t<sub>gpr</sub>) / "
        "t<sub>baseline</sub> on mean t<sub>o</sub>: <b id=\"improvement\">{:.1f}&nbsp;%</b> "
        "(the paper: 55.2&nbsp;%). ",
        100 * *r.improvement_vs_baseline);
  if (r.ratio_to_oracle)
    s += fmt::format("gpr / oracle on mean t<sub>o</sub>: <b id=\"ratio-oracle\">{:.2f}</b>.",
                     *r.ratio_to_oracle);
  return s + "</p>\n";
}

std::string table3(const BenchReport& r, bool paper) {
  std::string s =
      "<table id=\"table3\"><tr><th>case</th><th>requested (mg)</th><th>in container (mg)</th>"
      "<th>strategy</th><th>seed</th><th>result (mg)</th><th>error (mg)</th>"
      "<th>t<sub>o</sub> (s)</th><th>t<sub>p</sub></th><th>t<sub>s</sub></th><th>t<sub>d</sub></th>"
      "<th>scoops / pours / shakes</th></tr>\n";
  const auto& paper_rows = paper_results();
  int last = -1;
  for (const auto& row : r.rows) {
    if (paper && row.request.index != last && row.request.index >= 1 &&
        row.request.index <= static_cast<int>(paper_rows.size())) {
      const auto& p = paper_rows[static_cast<std::size_t>(row.request.index - 1)];
      s += fmt::format(
          "<tr class=\"paper\"><td>{}</td><td>{:g}</td><td>{:g}</td><td>paper</td><td></td>"
          "<td>{:g}</td><td>{:+.1f}</td><td>{:g}</td><td>{:g}</td><td>{:g}</td><td>{:g}</td><td></"
          "td></tr>\n",
          row.request.index, row.request.target_mg, row.request.container_mg, p.result_mg,
          p.result_mg - row.request.target_mg, p.t_o_s, p.t_p_s, p.t_s_s, p.t_d_s);
    }
    last = row.request.index;
    if (!row.completed) {
      s += fmt::format(
          "<tr class=\"failed\"><td>{}</td><td>{:g}</td><td>{:g}</td><td>{}</td><td>{}</td>"
          "<td colspan=\"7\">failed: {}</td></tr>\n",
          row.request.index, row.request.target_mg, row.request.container_mg,
          supervisor::to_string(row.strategy), row.seed, svg::escape(row.message));
      continue;
    }
    const auto& d = row.result;
    s += fmt::format(
        "<tr{}><td>{}</td><td>{:g}</td><td>{:g}</td><td>{}</td><td>{}</td><td>{:.2f}</td>"
        "<td>{:+.2f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td>"
        "<td>{} / {} / {}</td></tr>\n",
        d.within_tolerance ? "" : " class=\"miss\"", row.request.index, row.request.target_mg,
        row.request.container_mg, supervisor::to_string(row.strategy), row.seed, d.dispensed_mg,
        d.error_mg, d.t_o_s, d.t_p_s, d.t_s_s, d.t_d_s, d.scoops, d.bulk_pours, d.shakes);
  }
  return s + "</table>\n";
}

std::string fig11(const BenchReport& r) {
  const auto requests = requests_of(r);
  std::vector<std::string> categories;
  for (const auto& q : requests)
    categories.push_back(fmt::format("{}: {:g} mg", q.index, q.target_mg));
  std::vector<svg::Series> series;
  for (Strategy st : r.strategies) {
    svg::Series se{supervisor::to_string(st), colour(st), {}, {}, {}};
    for (const auto& q : requests) se.y.push_back(mean_of(r, q.index, st, &DispenseResult::t_o_s));
    series.push_back(se);
  }
  svg::Axes a{"fig11",
              "Fig. 11: t_o per request by strategy",
              "request",
              "t_o (s)",
              std::max(560, 70 * static_cast<int>(categories.size()) + 80),
              380};
  return svg::grouped_bars(a, categories, series);
}

std::string fig10(const std::vector<ModelPoint>& points, const char* id, const char* title) {
  svg::Series se{"prediction ± 2 sd", "#1f77b4", {}, {}, {}};
  for (const auto& p : points) {
    se.x.push_back(p.actual_mg);
    se.y.push_back(p.predicted_mg);
    se.y_err.push_back(2.0 * p.sd_mg);
  }
  svg::Axes a{id, title, "actual (mg)", "predicted (mg)", 460, 420};
  return svg::scatter(a, {se}, true);
}

std::string learning_curve(const ModelEvaluation& ev) {
  svg::Series scoop{"scoop RMSE", "#1f77b4", {}, {}, {}}, pour{"pour RMSE", "#ff7f0e", {}, {}, {}};
  for (const auto& p : ev.curve) {
    scoop.x.push_back(p.training_trials);
    scoop.y.push_back(p.scoop_rmse_mg);
    pour.x.push_back(p.training_trials);
    pour.y.push_back(p.pour_rmse_mg);
  }
  svg::Axes a{"learning-curve",
              "Learning curve: held-out error against training trials",
              "trials fitted (of each kind)",
              "RMSE (mg)",
              560,
              380};
  return svg::lines(a, {scoop, pour});
}

std::string model_stats(const std::vector<ModelPoint>& pts) {
  if (pts.empty()) return "no held-out trials";
  double se = 0, sd = 0;
  int inside = 0;
  for (const auto& p : pts) {
    se += (p.predicted_mg - p.actual_mg) * (p.predicted_mg - p.actual_mg);
    sd += p.sd_mg;
    if (std::abs(p.predicted_mg - p.actual_mg) <= 2 * p.sd_mg) ++inside;
  }
  const double n = static_cast<double>(pts.size());
  return fmt::format(
      "{} held-out trials, RMSE {:.2f} mg, mean sd {:.2f} mg, {:.0f}&nbsp;% within &plusmn;2 sd",
      pts.size(), std::sqrt(se / n), sd / n, 100.0 * inside / n);
}

}  // namespace

std::string render_report_html(const BenchReport& r, const ModelEvaluation& ev,
                               const ReportInputs& in) {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
      "<title>granular bench report</title>\n<style>\n"
      "body{font-family:sans-serif;margin:24px;max-width:1200px;color:#222}\n"
      "table{border-collapse:collapse;margin:8px 0 16px}td,th{border:1px solid #bbb;padding:3px "
      "7px;"
      "text-align:right;font-size:13px}th{background:#eee}tr.paper td{color:#777;font-style:italic}"
      "tr.miss td,tr.failed td{background:#fdd}\nfigure{display:inline-block;margin:8px}"
      "figcaption{font-size:12px;max-width:560px}\n</style></head><body>\n";
  h += fmt::format(
      "<h1>granular bench</h1>\n<p>Suite <code>{}</code> on cell <b>{}</b>, material <b>{}</b>; "
      "tolerance &plusmn;{:g} mg; {} runs. Times are the simulated cell's clock.</p>\n",
      svg::escape(in.suite_name), svg::escape(in.cell.name), svg::escape(in.cell.material.name),
      in.cell.tolerance_mg, r.rows.size());
  h += "<h2>Summary</h2>\n" + summary_table(r);
  h += "<h2>Fig. 11: gpr against baseline per request</h2>\n<figure>" + fig11(r) +
       "<figcaption>Mean t<sub>o</sub> = t<sub>p</sub> + t<sub>s</sub> + t<sub>d</sub> per request "
       "(over its seeds) for each strategy.</figcaption></figure>\n";
  h += "<h2>Fig. 10: predicted against actual</h2>\n";
  h += fmt::format(
      "<p>Models fitted to the training trials only ({} scoop, {} pour); held out: {}</p>\n",
      ev.scoop_training, ev.pour_training, svg::escape(ev.held_out));
  h += "<figure>" + fig10(ev.scoop, "fig10-scoop", "Scooping: predicted vs actual") +
       "<figcaption>" + model_stats(ev.scoop) + "</figcaption></figure>\n";
  h += "<figure>" + fig10(ev.pour, "fig10-pour", "Bulk pouring: predicted vs actual") +
       "<figcaption>" + model_stats(ev.pour) + "</figcaption></figure>\n";
  h += "<h2>Learning curve</h2>\n<figure>" + learning_curve(ev) + "<figcaption>Error on " +
       svg::escape(ev.curve_held_out) +
       " of models fitted to the first N trials recorded before them.</figcaption></figure>\n";
  h += "<h2>Table 3: time breakdown per request</h2>\n" + table3(r, in.paper_suite);
  h += "</body></html>\n";
  return h;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + fmt::format(".tmp{}", ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw UsageError("cannot write " + path.string());
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw UsageError("cannot write " + path.string() + " (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw UsageError("cannot write " + path.string() + ": " + ec.message());
  }
}

void write_report(const std::filesystem::path& dir, const BenchReport& report,
                  const ModelEvaluation& models, const ReportInputs& inputs,
                  const std::vector<BenchRequest>& suite) {
  write_file_atomically(dir / "suite.csv", to_csv(suite));
  write_file_atomically(dir / "bench.json", to_json(report) + "\n");
  write_file_atomically(dir / "report.html", render_report_html(report, models, inputs));
}

}  // namespace granular::eval
