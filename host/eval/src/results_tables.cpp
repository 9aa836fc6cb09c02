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
double tolerance_of(const ResultRun& r) {
  const auto& in = inputs(r);
  return in.contains("tolerance_mg") && in["tolerance_mg"].is_number()
             ? in["tolerance_mg"].get<double>()
             : 1.0;
}
std::string scoop_model_of(const ResultRun& r) {
  const auto& in = inputs(r);
  return in.contains("scoop_model") && in["scoop_model"].is_string()
             ? in["scoop_model"].get<std::string>()
             : "";
}
/// At the paper's +/-1 mg with the default scoop model (runs made before the scoop model
/// was named used the default of their commit).
bool standard(const ResultRun& r) {
  const std::string model = scoop_model_of(r);
  return tolerance_of(r) == 1.0 && (model.empty() || model == "seen");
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
  if (tolerance_of(r) != 1.0) s += fmt::format(", +/-{} mg", tolerance_of(r));
  if (scoop_model_of(r) == "paper") s += ", the paper's scoop model";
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
    if (!g || !standard(r) || (!nominal(r) && mismatches_of(r).size() <= 3)) continue;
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
    t += "| strategy | runs | within tolerance (truth) | mean abs error | max abs error | within "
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
      "| gpr 100 % within its tolerance by truth on every run (suites, materials, "
      "mismatches, tolerances) | {} of {} runs at 100 %{} | {} |\n",
      all_in, n, below.empty() ? "" : "; below: " + below, all_in == n ? "yes" : "no");
  for (const auto& r : set.runs) {
    if (!nominal(r) || !material_of(r).empty() || !standard(r) ||
        !r.bench.value("strongest_baseline", nlohmann::json()).is_string())
      continue;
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

/// The run of `suite` on the default material without mismatches, at `tolerance_mg`, with
/// the default scoop model or (`paper_model`) the paper's; null if there is none.
const ResultRun* find_run(const ResultSet& set, const std::string& suite, double tolerance_mg,
                          bool paper_model = false) {
  for (const auto& r : set.runs)
    if (suite_of(r) == suite && material_of(r).empty() && nominal(r) &&
        tolerance_of(r) == tolerance_mg && (scoop_model_of(r) == "paper") == paper_model &&
        strategy(r, "gpr"))
      return &r;
  return nullptr;
}

std::string yes_no(bool met) {
  return met ? "yes" : "no";
}

/// The goals past the paper: +/-0.5 mg, 5-20 mg targets, the scoop model that sees, a new
/// material after 20 cycles with transfer. A goal without its run says so.
std::string beyond(const ResultSet& set) {
  std::string t = "| goal | measured | met |\n|---|---|---|\n";
  const std::string missing = "no run committed";
  // +/-0.5 mg on the paper suite and the held-out suite, against the same suite at +/-1 mg.
  std::vector<std::string> tight_suites;
  for (const auto& r : set.runs)
    if (tolerance_of(r) == 0.5 && suite_of(r).rfind("small:", 0) != 0 && material_of(r).empty() &&
        nominal(r))
      tight_suites.push_back(suite_of(r));
  if (tight_suites.empty()) t += "| gpr 100 % within +/-0.5 mg by truth | " + missing + " | no |\n";
  for (const std::string& suite : tight_suites) {
    const ResultRun* tight = find_run(set, suite, 0.5);
    const ResultRun* loose = find_run(set, suite, 1.0);
    if (!tight) continue;
    const auto& g = *strategy(*tight, "gpr");
    const double w = num(g, "within_tolerance_rate");
    t += fmt::format("| gpr 100 % within +/-0.5 mg by truth, {} | {} | {} |\n", suite, percent(w),
                     yes_no(w >= 1.0));
    const double ratio =
        loose ? num(g, "mean_t_o_s") / num(*strategy(*loose, "gpr"), "mean_t_o_s") : std::nan("");
    t += fmt::format(
        "| gpr mean t_o at +/-0.5 mg at most 1.3x that at +/-1 mg, {} | {} | {} |\n", suite,
        loose ? fmt::format("{} against {} ({}x)", fixed(num(g, "mean_t_o_s"), 1, " s"),
                            fixed(num(*strategy(*loose, "gpr"), "mean_t_o_s"), 1, " s"),
                            fixed(ratio, 2))
              : missing + " at +/-1 mg",
        yes_no(ratio <= 1.3));
  }
  // Small targets at +/-0.5 mg.
  const ResultRun* small = nullptr;
  for (const auto& r : set.runs)
    if (suite_of(r).rfind("small:", 0) == 0 && tolerance_of(r) == 0.5 && nominal(r) &&
        material_of(r).empty())
      small = &r;
  if (small) {
    const auto& g = *strategy(*small, "gpr");
    const double w = num(g, "within_tolerance_rate"), t_o = num(g, "mean_t_o_s");
    t += fmt::format("| gpr 100 % within +/-0.5 mg by truth on {} (5-20 mg) | {} | {} |\n",
                     suite_of(*small), percent(w), yes_no(w >= 1.0));
    t += fmt::format("| gpr mean t_o under 40 s on {} at +/-0.5 mg | {} | {} |\n", suite_of(*small),
                     fixed(t_o, 1, " s"), yes_no(t_o < 40.0));
  } else {
    t += "| gpr 100 % within +/-0.5 mg on small:N (5-20 mg), mean t_o under 40 s | " + missing +
         " | no |\n";
  }
  // The scoop model: the paper suite's held-out check, and t_s against the paper's inputs.
  const ResultRun* seen = find_run(set, "paper", 1.0);
  const ResultRun* paper_model = find_run(set, "paper", 1.0, true);
  double rmse = std::nan("");
  if (seen)
    for (const auto& c : inputs(*seen).value("scoop_model_checks", nlohmann::json::array()))
      if (c.value("scoop_model", "") == "seen") rmse = num(c, "rmse_mg");
  t +=
      fmt::format("| the seen scoop model's held-out RMSE at most 20 mg, paper suite | {} | {} |\n",
                  std::isfinite(rmse) ? fixed(rmse, 1, " mg") : missing, yes_no(rmse <= 20.0));
  if (seen && paper_model) {
    const double a = num(*strategy(*seen, "gpr"), "mean_t_s_s");
    const double b = num(*strategy(*paper_model, "gpr"), "mean_t_s_s");
    const double lower = 1.0 - a / b;
    t += fmt::format(
        "| gpr mean t_s at least 30 % lower with the seen scoop model than with the paper's, "
        "paper suite | {} against {} ({} lower) | {} |\n",
        fixed(a, 1, " s"), fixed(b, 1, " s"), percent(lower), yes_no(lower >= 0.3));
  } else {
    t += "| gpr mean t_s at least 30 % lower with the seen scoop model than with the paper's | " +
         missing + " | no |\n";
  }
  // Batch prediction against scikit-learn (bench_gpr), CPU time per point.
  double batch_ratio = std::nan("");
  if (!set.gpr.is_null())
    for (const auto& op : set.gpr.value("operations", nlohmann::json::array()))
      if (op.value("name", "") == "predict_batch_per_point/n=100")
        batch_ratio = num(op, "ratio_cpu");
  t += fmt::format(
      "| batch prediction (mean + std, a batch of 100 at n = 100) at least 2x scikit-learn per "
      "point (CPU) | {} | {} |\n",
      std::isfinite(batch_ratio) ? fixed(batch_ratio, 1, "x") : missing,
      yes_no(batch_ratio >= 2.0));
  // A new material in 20 cycles.
  if (set.transfers.empty())
    t += "| a held-out material after 20 cycles with transfer: 100 % within, mean t_o at most "
         "1.3x its own after 100 | " +
         missing + " | no |\n";
  for (const auto& r : set.transfers)
    for (const auto& g : r.bench.value("goals", nlohmann::json::array())) {
      const double w = num(g, "within_tolerance_rate_20_transfer");
      const double ratio = num(g, "t_o_ratio_to_100_plain");
      t += fmt::format(
          "| {} held out, after 20 cycles with transfer: 100 % within +/-1 mg on {} requests, "
          "mean t_o at most 1.3x its own after 100 cycles without | {} within, {}x | {} |\n",
          g.value("material", ""), r.bench.value("requests", 0), percent(w), fixed(ratio, 2),
          yes_no(g.value("met", false)));
    }
  return t;
}

/// Prediction, ours against scikit-learn on the same data in the same run (bench_gpr).
std::string gpr_table(const ResultSet& set) {
  if (set.gpr.is_null()) return "No bench_gpr run committed.\n";
  auto time = [](double s) {
    return !std::isfinite(s) ? std::string("-")
           : s < 1e-3        ? fmt::format("{:.2f} us", s * 1e6)
           : s < 1.0         ? fmt::format("{:.2f} ms", s * 1e3)
                             : fmt::format("{:.2f} s", s);
  };
  std::string t = fmt::format(
      "From docs/results/gpr-predict/ (commit {}); predictions per point.\n\n"
      "| operation | ours wall / CPU | scikit-learn wall / CPU | sk/ours (CPU) |\n"
      "|---|---|---|---|\n",
      set.gpr_commit);
  for (const auto& op : set.gpr.value("operations", nlohmann::json::array()))
    t += fmt::format("| {} | {} / {} | {} / {} | {} |\n", op.value("name", ""),
                     time(num(op, "ours_wall_s")), time(num(op, "ours_cpu_s")),
                     time(num(op, "sklearn_wall_s")), time(num(op, "sklearn_cpu_s")),
                     fixed(num(op, "ratio_cpu"), 1, "x"));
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
      "| run | commit | source at the start | doses | within +/-1 mg (truth) | within (scale) | "
      "doses an hour (simulated) | mean s a dose | records verified |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : set.queues) {
    const double doses = num(r.bench, "doses");
    t += fmt::format("| {} | {} | {} | {} | {} of {} | {} of {} | {} | {} | {} |\n", r.name,
                     r.commit.substr(0, 12), fixed(num(r.bench, "source_mg"), 0, " mg"),
                     fixed(doses, 0), fixed(num(r.bench, "within_tolerance_by_truth"), 0),
                     fixed(doses, 0), fixed(num(r.bench, "within_tolerance_by_scale"), 0),
                     fixed(doses, 0), fixed(num(r.bench, "doses_per_hour"), 1),
                     fixed(num(r.bench, "cell_s") / doses, 1, " s"),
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
    const auto transfer = entry.path() / "transfer.json";
    const bool is_bench = std::filesystem::exists(bench);
    if (!is_bench && std::filesystem::exists(transfer)) {
      ResultRun run;
      run.name = entry.path().filename().string();
      run.bench = read_json(transfer);
      if (!run.bench.contains("arms"))
        throw UsageError(transfer.string() +
                         ": no \"arms\" (written by granular bench --suite transfer:N --out)");
      run.commit = commit_of(entry.path() / "command.txt");
      set.transfers.push_back(std::move(run));
      continue;
    }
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
  std::sort(set.transfers.begin(), set.transfers.end(), by_name);
  const auto sweep = results_dir / "baseline-sweep" / "sweep.json";
  if (std::filesystem::exists(sweep)) set.sweep = read_json(sweep);
  const auto gpr = results_dir / "gpr-predict" / "comparison.json";
  if (std::filesystem::exists(gpr)) {
    set.gpr = read_json(gpr);
    set.gpr_commit = commit_of(results_dir / "gpr-predict" / "command.txt");
  }
  const auto settling = results_dir / "balance-settling" / "settling.json";
  if (std::filesystem::exists(settling)) set.settling = read_json(settling);
  return set;
}

std::map<std::string, std::string> render_result_tables(const ResultSet& set) {
  // Runs of several commits: each commit named with its runs (the runs tables name each
  // run's commit too).
  std::map<std::string, std::vector<std::string>> by_commit;
  for (const auto& r : set.runs) by_commit[r.commit].push_back(r.name);
  for (const auto& r : set.transfers) by_commit[r.commit].push_back(r.name);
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
          {"beyond", beyond(set) + from},     {"gpr-predict", gpr_table(set)},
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
