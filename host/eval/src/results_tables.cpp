#include "granular/eval/results_tables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "granular/common/errors.hpp"

namespace granular::eval {

namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError("cannot read " + path.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json read_json(const std::filesystem::path& path) {
  try {
    return nlohmann::json::parse(read_text(path));
  } catch (const nlohmann::json::exception& e) {
    throw UsageError(fmt::format("{}: not JSON: {}", path.string(), e.what()));
  }
}

double num(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

std::string fixed(double x, int decimals, const char* unit = "") {
  return std::isfinite(x) ? fmt::format("{:.{}f}{}", x, decimals, unit) : std::string("-");
}
std::string percent(double x) {
  return std::isfinite(x) ? fmt::format("{:.1f} %", 100.0 * x) : "-";
}

const nlohmann::json& inputs(const ResultRun& r) {
  return r.bench.at("inputs");
}
std::string suite_of(const ResultRun& r) {
  return inputs(r).value("suite", "");
}
std::string material_of(const ResultRun& r) {
  return inputs(r).value("material", "");
}
std::vector<std::string> mismatches_of(const ResultRun& r) {
  return inputs(r).value("mismatches", std::vector<std::string>{});
}
bool nominal(const ResultRun& r) {
  return mismatches_of(r).empty();
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// What a run measured, in words: suite, material, mismatches.
std::string label(const ResultRun& r) {
  std::string s = suite_of(r) == "paper" ? "paper suite" : suite_of(r);
  s += ", " + inputs(r).value("material_name", material_of(r));
  // Every mismatch at once is "all" (as `--mismatch all` says it), not a list of eight.
  if (!nominal(r))
    s += ", mismatch " + (mismatches_of(r).size() > 3
                              ? fmt::format("all ({})", mismatches_of(r).size())
                              : join(mismatches_of(r)));
  return s;
}

const nlohmann::json* strategy(const ResultRun& r, const char* name) {
  const auto& s = r.bench.at("strategies");
  return s.contains(name) ? &s[name] : nullptr;
}

int requests_of(const ResultRun& r) {
  const auto* g = strategy(r, "gpr");
  return g ? g->value("runs", 0) : 0;
}

std::string headline(const ResultSet& set) {
  std::string t =
      "| run | requests | gpr within +/-1 mg (truth) | gpr mean t_o | strongest baseline | its "
      "mean t_o | gpr faster by | gpr / oracle |\n|---|---|---|---|---|---|---|---|\n";
  // The nominal runs and the one with every mismatch at once; each mismatch alone is in the
  // goals and the runs tables of docs/results.md.
  for (const auto& r : set.runs) {
    const auto* g = strategy(r, "gpr");
    if (!g || (!nominal(r) && mismatches_of(r).size() <= 3)) continue;
    const std::string strongest = r.bench.value("strongest_baseline", nlohmann::json()).is_string()
                                      ? r.bench["strongest_baseline"].get<std::string>()
                                      : "";
    const auto* b = strongest.empty() ? nullptr : strategy(r, strongest.c_str());
    t += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", label(r), requests_of(r),
                     percent(num(*g, "within_tolerance_rate")),
                     fixed(num(*g, "mean_t_o_s"), 1, " s"), strongest.empty() ? "-" : strongest,
                     b ? fixed(num(*b, "mean_t_o_s"), 1, " s") : "-",
                     percent(num(r.bench, "improvement_vs_strongest")),
                     fixed(num(r.bench, "ratio_to_oracle"), 2));
  }
  return t;
}

std::string runs_tables(const ResultSet& set) {
  std::string t;
  for (const auto& r : set.runs) {
    t += fmt::format("\n#### {} (`docs/results/{}/`, commit {})\n\n", label(r), r.name, r.commit);
    t += "| strategy | runs | within +/-1 mg (truth) | mean abs error | max abs error | within "
         "(scale) "
         "| mean t_o | median t_o | mean t_p | mean t_s | mean t_d |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& [name, s] : r.bench.at("strategies").items())
      t += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", name, s.value("runs", 0),
          percent(num(s, "within_tolerance_rate")), fixed(num(s, "mean_abs_error_mg"), 3, " mg"),
          fixed(num(s, "max_abs_error_mg"), 3, " mg"),
          percent(num(s, "scale_within_tolerance_rate")), fixed(num(s, "mean_t_o_s"), 1, " s"),
          fixed(num(s, "median_t_o_s"), 1, " s"), fixed(num(s, "mean_t_p_s"), 1, " s"),
          fixed(num(s, "mean_t_s_s"), 1, " s"), fixed(num(s, "mean_t_d_s"), 1, " s"));
    std::string impr;
    const nlohmann::json improvement = r.bench.value("improvement_vs", nlohmann::json::object());
    for (const auto& [name, v] : improvement.items())
      impr += fmt::format("{}{} {}", impr.empty() ? "" : "; ", name,
                          percent(v.is_number() ? v.get<double>() : std::nan("")));
    if (!impr.empty()) t += "\ngpr faster than: " + impr + ".\n";
  }
  return t;
}

/// The slowest gpr request of a run (its t_o), NaN if none.
double max_gpr_t_o(const ResultRun& r) {
  double worst = std::nan("");
  if (!r.bench.contains("requests") || !r.bench["requests"].is_array()) return worst;
  for (const auto& q : r.bench["requests"])
    if (q.value("strategy", "") == "gpr") {
      const double t = num(q, "t_o_s");
      if (std::isfinite(t) && !(t <= worst)) worst = t;
    }
  return worst;
}

std::string goals(const ResultSet& set) {
  std::string t = "| goal | measured | met |\n|---|---|---|\n";
  // Accuracy: every run, gpr, by the truth; the runs below 100 % named.
  int n = 0, all_in = 0;
  std::string below;
  for (const auto& r : set.runs) {
    const auto* g = strategy(r, "gpr");
    if (!g) continue;
    ++n;
    const double w = num(*g, "within_tolerance_rate");
    if (w >= 1.0) {
      ++all_in;
    } else {
      below += fmt::format("{}{}: {}", below.empty() ? "" : "; ", label(r), percent(w));
    }
  }
  t += fmt::format(
      "| gpr 100 % within +/-1 mg by truth on every run (suites, materials, "
      "mismatches) | {} of {} runs at 100 %{} | {} |\n",
      all_in, n, below.empty() ? "" : "; below: " + below, all_in == n ? "yes" : "no");
  for (const auto& r : set.runs) {
    if (!nominal(r) || !material_of(r).empty()) continue;
    const double impr = num(r.bench, "improvement_vs_strongest");
    const std::string strongest = r.bench.value("strongest_baseline", nlohmann::json()).is_string()
                                      ? r.bench["strongest_baseline"].get<std::string>()
                                      : "-";
    t += fmt::format(
        "| gpr at least 55 % faster than the strongest baseline, {} | {} (against {}) "
        "| {} |\n",
        label(r), percent(impr), strongest, impr >= 0.55 ? "yes" : "no");
    const double ratio = num(r.bench, "ratio_to_oracle");
    t += fmt::format("| gpr at most 1.3x the oracle's mean t_o, {} | {} | {} |\n", label(r),
                     fixed(ratio, 2), ratio <= 1.3 ? "yes" : "no");
    if (suite_of(r).rfind("thin:", 0) == 0) {
      // Thin sources: the edge case the pile is built for.
      const double t_o = num(*strategy(r, "gpr"), "mean_t_o_s");
      t += fmt::format("| gpr mean t_o under 75 s on {} | {} | {} |\n", suite_of(r),
                       fixed(t_o, 1, " s"), t_o < 75.0 ? "yes" : "no");
      const double worst = max_gpr_t_o(r);
      t += fmt::format("| no gpr request over 150 s on {} | slowest {} | {} |\n", suite_of(r),
                       fixed(worst, 1, " s"), worst <= 150.0 ? "yes" : "no");
    }
    if (suite_of(r) == "paper") {
      const double t_o = num(*strategy(r, "gpr"), "mean_t_o_s");
      t += fmt::format("| gpr mean t_o under 40 s on the paper suite | {} | {} |\n",
                       fixed(t_o, 1, " s"), t_o < 40.0 ? "yes" : "no");
    }
  }
  return t;
}

std::string sweep_table(const ResultSet& set) {
  if (set.sweep.is_null()) return "No sweep committed.\n";
  std::string t = fmt::format(
      "Suite `{}`, baseline only, one run per threshold; chosen: the threshold with the least mean "
      "t_o among those with the highest within-tolerance rate (by truth).\n\n"
      "| pile score threshold | within +/-1 mg (truth) | mean t_o | mean t_p | mean t_d | chosen "
      "|\n"
      "|---|---|---|---|---|---|\n",
      set.sweep.value("suite", ""));
  const double best = num(set.sweep, "best_score");
  for (const auto& row : set.sweep.at("scores"))
    t +=
        fmt::format("| {} | {} | {} | {} | {} | {} |\n", fixed(num(row, "score"), 2),
                    percent(num(row, "within_tolerance_rate")),
                    fixed(num(row, "mean_t_o_s"), 1, " s"), fixed(num(row, "mean_t_p_s"), 1, " s"),
                    fixed(num(row, "mean_t_d_s"), 1, " s"), num(row, "score") == best ? "yes" : "");
  return t;
}

/// The first word of command.txt's "commit:" line; UsageError when there is none.
std::string commit_of(const std::filesystem::path& command_txt) {
  std::istringstream command(read_text(command_txt));
  std::string line, commit;
  while (std::getline(command, line))
    if (line.rfind("commit:", 0) == 0) {
      std::istringstream words(line.substr(7));
      words >> commit;
    }
  if (commit.empty()) throw UsageError(command_txt.string() + ": no \"commit:\" line");
  return commit;
}

/// The dosing server's queue runs beside the commercial reference (about 100 doses an hour).
std::string queue_table(const ResultSet& set) {
  std::string t =
      "| run | commit | doses | within +/-1 mg (truth) | within (scale) | doses an hour "
      "(simulated) | mean s a dose | records verified |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : set.queues) {
    const double doses = num(r.bench, "doses");
    t += fmt::format(
        "| {} | {} | {} | {} of {} | {} of {} | {} | {} | {} |\n", r.name, r.commit.substr(0, 12),
        fixed(doses, 0), fixed(num(r.bench, "within_tolerance_by_truth"), 0), fixed(doses, 0),
        fixed(num(r.bench, "within_tolerance_by_scale"), 0), fixed(doses, 0),
        fixed(num(r.bench, "doses_per_hour"), 1), fixed(num(r.bench, "cell_s") / doses, 1, " s"),
        r.bench.value("records_verified", false) ? "yes" : "no");
  }
  return t + "\nThe commercial reference: about 100 doses an hour at some 35 s a dose.\n";
}

/// The balance's settled value: the host's stream estimate against the balance's stable flag.
std::string settling_table(const ResultSet& set) {
  if (set.settling.is_null()) return "No balance-settling run.\n";
  std::string t =
      "| method | median time | p90 time | median abs error | max abs error | within 0.1 mg |\n"
      "| --- | --- | --- | --- | --- | --- |\n";
  for (const auto& [key, label] :
       {std::pair<const char*, const char*>{"estimate", "settled estimate"},
        {"stable_flag", "stable flag"}}) {
    const nlohmann::json m = set.settling.value(key, nlohmann::json::object());
    t += fmt::format(
        "| {} | {} | {} | {} | {} | {} |\n", label, fixed(num(m, "median_time_ms"), 0, " ms"),
        fixed(num(m, "p90_time_ms"), 0, " ms"), fixed(num(m, "median_abs_error_mg"), 3, " mg"),
        fixed(num(m, "max_abs_error_mg"), 3, " mg"), fixed(100 * num(m, "within_0_1_mg"), 0, " %"));
  }
  return t;
}

}  // namespace

ResultSet load_results(const std::filesystem::path& results_dir) {
  ResultSet set;
  std::error_code ec;
  if (!std::filesystem::is_directory(results_dir, ec))
    throw UsageError(results_dir.string() + ": not a directory");
  for (const auto& entry : std::filesystem::directory_iterator(results_dir)) {
    if (!entry.is_directory()) continue;
    const auto bench = entry.path() / "bench.json";
    const auto queue = entry.path() / "queue.json";
    const bool is_bench = std::filesystem::exists(bench);
    if (!is_bench && !std::filesystem::exists(queue)) continue;
    ResultRun run;
    run.name = entry.path().filename().string();
    run.bench = read_json(is_bench ? bench : queue);
    if (is_bench && (!run.bench.contains("inputs") || !run.bench["inputs"].is_object()))
      throw UsageError(bench.string() + ": no \"inputs\" object (written by granular bench --out)");
    if (!is_bench && !run.bench.contains("doses_per_hour"))
      throw UsageError(
          queue.string() +
          ": no \"doses_per_hour\" (written by granular bench --suite queue:N --json)");
    run.commit = commit_of(entry.path() / "command.txt");
    (is_bench ? set.runs : set.queues).push_back(std::move(run));
  }
  const auto by_name = [](const ResultRun& a, const ResultRun& b) { return a.name < b.name; };
  std::sort(set.runs.begin(), set.runs.end(), by_name);
  std::sort(set.queues.begin(), set.queues.end(), by_name);
  const auto sweep = results_dir / "baseline-sweep" / "sweep.json";
  if (std::filesystem::exists(sweep)) set.sweep = read_json(sweep);
  const auto settling = results_dir / "balance-settling" / "settling.json";
  if (std::filesystem::exists(settling)) set.settling = read_json(settling);
  return set;
}

std::map<std::string, std::string> render_result_tables(const ResultSet& set) {
  // Runs of several commits: each commit named with its runs (the runs tables name each
  // run's commit too).
  std::map<std::string, std::vector<std::string>> by_commit;
  for (const auto& r : set.runs) by_commit[r.commit].push_back(r.name);
  std::string from;
  if (by_commit.size() <= 1) {
    from = fmt::format("\nAll runs from commit {}.\n",
                       by_commit.empty() ? "-" : by_commit.begin()->first);
  } else {
    from = "\nRuns from more than one commit:";
    for (const auto& [commit, names] : by_commit)
      from += fmt::format(" commit {}: {};", commit, join(names));
    from.back() = '.';
    from += "\n";
  }
  return {{"headline", headline(set) + from}, {"goals", goals(set) + from},
          {"runs", runs_tables(set)},         {"sweep", sweep_table(set)},
          {"queue", queue_table(set)},        {"balance-settling", settling_table(set)}};
}

std::string replace_sections(const std::string& text,
                             const std::map<std::string, std::string>& sections,
                             const std::string& origin) {
  const std::string begin_tag = "<!-- results:";
  std::string out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t b = text.find(begin_tag, pos);
    if (b == std::string::npos) break;
    const std::size_t name_end = text.find(' ', b + begin_tag.size());
    const std::string name = text.substr(b + begin_tag.size(), name_end - b - begin_tag.size());
    const std::size_t line_end = text.find('\n', b);
    if (name_end == std::string::npos || line_end == std::string::npos ||
        text.compare(name_end, 7, " begin ") != 0)
      throw UsageError(
          fmt::format("{}: a results marker that is not '<!-- results:NAME begin ... "
                      "-->' (offset {})",
                      origin, b));
    const std::string end_tag = "<!-- results:" + name + " end -->";
    const std::size_t e = text.find(end_tag, line_end);
    if (e == std::string::npos)
      throw UsageError(fmt::format("{}: results section '{}' has no end marker", origin, name));
    const auto it = sections.find(name);
    if (it == sections.end())
      throw UsageError(fmt::format("{}: unknown results section '{}'", origin, name));
    out += text.substr(pos, line_end + 1 - pos);
    out += it->second;
    if (!it->second.empty() && it->second.back() != '\n') out += "\n";
    pos = e;
    out += end_tag;
    pos = e + end_tag.size();
  }
  return out + text.substr(pos);
}

}  // namespace granular::eval
