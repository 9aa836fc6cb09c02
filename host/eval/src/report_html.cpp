#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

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
    case Strategy::baseline_saturate:
      return "#9467bd";
    case Strategy::gpr_no_pour:
      return "#ff7f0e";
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
      "<table id=\"summary\"><tr><th>strategy</th><th>runs</th><th>within &plusmn;tol (truth)</th>"
      "<th>mean |error| (mg)</th><th>max |error| (mg)</th><th>within by the scale</th>"
      "<th>mean t<sub>o</sub> (s)</th><th>median t<sub>o</sub> (s)</th><th>mean t<sub>p</sub></th>"
      "<th>mean t<sub>s</sub></th><th>mean t<sub>d</sub></th></tr>\n";
  for (Strategy st : r.strategies) {
    const auto& m = r.summary.at(st);
    s += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}&nbsp;%{}</td><td>{}</td><td>{}</td><td>{}&nbsp;%</td>"
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        supervisor::to_string(st), m.runs, num(100 * m.within_tolerance_rate, 1),
        m.scored_by == "truth" ? "" : " (scale)", num(m.mean_abs_error_mg, 3),
        num(m.max_abs_error_mg, 3), num(100 * m.scale_within_tolerance_rate, 1),
        num(m.mean_t_o_s, 1), num(m.median_t_o_s, 1), num(m.mean_t_p_s, 1), num(m.mean_t_s_s, 1),
        num(m.mean_t_d_s, 1));
  }
  s += "</table>\n<p>";
  for (const auto& [other, value] : r.improvement_vs) {
    const std::string name = supervisor::to_string(other);
    s += fmt::format(
        "Improvement of gpr over {0}, (t<sub>{0}</sub> &minus; t<sub>gpr</sub>) / t<sub>{0}</sub> "
        "on mean t<sub>o</sub>: <b id=\"{1}\">{2:.1f}&nbsp;%</b>{3}. ",
        name, other == Strategy::baseline ? "improvement" : "improvement-" + name, 100 * value,
        r.strongest_comparison && *r.strongest_comparison == other
            ? " (the strongest comparison; the paper: 55.2&nbsp;% against its benchmark)"
            : "");
  }
  if (r.ratio_to_oracle)
    s += fmt::format("gpr / oracle on mean t<sub>o</sub>: <b id=\"ratio-oracle\">{:.2f}</b>.",
                     *r.ratio_to_oracle);
  return s + "</p>\n";
}

/// The oracle takes gpr's decisions on the world's true masses with the same motions; the
/// requests on which gpr was faster anyway, and why.
std::string oracle_notes(const BenchReport& r) {
  if (!r.summary.count(Strategy::gpr) || !r.summary.count(Strategy::oracle)) return {};
  std::string s;
  int n = 0;
  for (const auto& q : requests_of(r)) {
    const double g = mean_of(r, q.index, Strategy::gpr, &DispenseResult::t_o_s);
    const double o = mean_of(r, q.index, Strategy::oracle, &DispenseResult::t_o_s);
    if (!(std::isfinite(g) && std::isfinite(o)) || g >= o) continue;
    const BenchRow* gr = nullptr;
    const BenchRow* orow = nullptr;
    for (const auto& row : r.rows) {
      if (row.request.index != q.index || !row.completed) continue;
      if (row.strategy == Strategy::gpr && !gr) gr = &row;
      if (row.strategy == Strategy::oracle && !orow) orow = &row;
    }
    ++n;
    s += fmt::format(
        "<li>request {}: gpr {:.1f} s, oracle {:.1f} s. gpr: {} scoop(s), {} pile stroke(s), {} "
        "pour(s), {} shake(s); oracle: {} scoop(s), {} pile stroke(s), {} pour(s), {} "
        "shake(s).</li>\n",
        q.index, g, o, gr->result.scoops, gr->result.pile_strokes, gr->result.bulk_pours,
        gr->result.shakes, orow->result.scoops, orow->result.pile_strokes, orow->result.bulk_pours,
        orow->result.shakes);
  }
  std::string h =
      "<p>The oracle is gpr's own method with the world's truth in place of the scale: it knows "
      "the source's and the scoop's true masses at every decision (no settling waits, no "
      "estimation error) and moves exactly as gpr does. It is a reference for what the scale's "
      "waits and the mass estimates cost, not a lower bound: its decisions go through the same "
      "models, its online updates differ from gpr's, and every scoop's capture and every pour's "
      "flow is a fresh random draw of the world, so on a single request gpr can be faster.";
  if (n == 0) return h + " On this suite it never was.</p>\n";
  return h +
         fmt::format(
             " Here gpr was faster on {} request(s): the counts show where the runs "
             "parted (a lucky scoop, fewer shakes).</p>\n<ul id=\"oracle-notes\">\n",
             n) +
         s + "</ul>\n";
}

std::string table3(const BenchReport& r, bool paper) {
  std::string s =
      "<table id=\"table3\"><tr><th>case</th><th>requested (mg)</th><th>in container (mg)</th>"
      "<th>strategy</th><th>seed</th><th>result (mg, truth)</th><th>error (mg)</th>"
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
        "<tr{}><td>{}</td><td>{:g}</td><td>{:g}</td><td>{}</td><td>{:x}</td><td>{}</td>"
        "<td>{:+.2f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td>"
        "<td>{} / {} / {}</td></tr>\n",
        within_by_truth(row) ? "" : " class=\"miss\"", row.request.index, row.request.target_mg,
        row.request.container_mg, supervisor::to_string(row.strategy), row.seed,
        d.true_dispensed_mg ? fmt::format("{:.2f}", *d.true_dispensed_mg)
                            : fmt::format("{:.2f} (scale)", d.dispensed_mg),
        truth_error_mg(row), d.t_o_s, d.t_p_s, d.t_s_s, d.t_d_s, d.scoops, d.bulk_pours, d.shakes);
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

std::string mismatch_list(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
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
      "tolerance &plusmn;{:g} mg; {} runs. Times are the simulated cell's clock. World "
      "mismatches: <b id=\"mismatches\">{}</b>. Accuracy is scored by the world's truth (what "
      "arrived in the target container); every strategy ran on its own copy of the trained "
      "store.</p>\n",
      svg::escape(in.suite_name), svg::escape(in.cell.name), svg::escape(in.cell.material.name),
      in.cell.tolerance_mg, r.rows.size(), svg::escape(mismatch_list(in.mismatches)));
  h += "<h2>Summary</h2>\n" + summary_table(r);
  h += "<h2>The oracle</h2>\n" + oracle_notes(r);
  h += "<h2>Fig. 11: t<sub>o</sub> per request and strategy</h2>\n<figure>" + fig11(r) +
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

std::string bench_json(const BenchReport& report, const std::string& inputs_json) {
  if (inputs_json.empty()) return to_json(report);
  nlohmann::json j = nlohmann::json::parse(to_json(report));
  j["inputs"] = nlohmann::json::parse(inputs_json);
  return j.dump(2);
}

void write_report(const std::filesystem::path& dir, const BenchReport& report,
                  const ModelEvaluation& models, const ReportInputs& inputs,
                  const std::vector<BenchRequest>& suite) {
  write_file_atomically(dir / "suite.csv", to_csv(suite));
  write_file_atomically(dir / "bench.json", bench_json(report, inputs.inputs_json) + "\n");
  write_file_atomically(dir / "report.html", render_report_html(report, models, inputs));
}

}  // namespace granular::eval
