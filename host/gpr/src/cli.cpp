#include "granular/gpr/cli.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>

#include "granular/common/errors.hpp"
#include "granular/gpr/csv.hpp"
#include "granular/gpr/inverse_solver.hpp"
#include "granular/gpr/model_file.hpp"

namespace granular::gpr {

namespace {

double parse_number(std::string_view s, const std::string& what) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) {
    throw UsageError(what + ": '" + std::string(s) + "' is not a number");
  }
  return v;
}

std::vector<std::string_view> split_commas(std::string_view text) {
  std::vector<std::string_view> out;
  while (!text.empty()) {
    const auto c = text.find(',');
    out.push_back(text.substr(0, c));
    if (c == std::string_view::npos) break;
    text.remove_prefix(c + 1);
  }
  return out;
}

std::map<std::string, InputBounds> parse_bounds(std::string_view text) {
  std::map<std::string, InputBounds> out;
  for (auto item : split_commas(text)) {
    const auto eq = item.find('=');
    const auto colon = item.find(':', eq == std::string_view::npos ? 0 : eq);
    if (eq == std::string_view::npos || eq == 0 || colon == std::string_view::npos) {
      throw UsageError("--bounds: '" + std::string(item) + "' is not name=lo:hi");
    }
    const std::string name(item.substr(0, eq));
    const double lo =
        parse_number(item.substr(eq + 1, colon - eq - 1), "--bounds " + name + " lower");
    const double hi = parse_number(item.substr(colon + 1), "--bounds " + name + " upper");
    if (!(lo <= hi))
      throw UsageError("--bounds " + name + ": lower " + fmt::format("{}", lo) + " > upper " +
                       fmt::format("{}", hi));
    out[name] = {lo, hi};
  }
  return out;
}

std::vector<double> inputs_from(const ModelSpec& spec, const std::map<std::string, double>& at) {
  std::vector<double> x(spec.input_count(), 0.0);
  std::vector<bool> seen(spec.input_count(), false);
  for (const auto& [name, v] : at) {
    const std::size_t j = spec.input_index(name);
    x[j] = v;
    seen[j] = true;
  }
  for (std::size_t j = 0; j < x.size(); ++j) {
    if (!seen[j]) throw UsageError("--at: missing input '" + spec.input_names[j] + "'");
  }
  return x;
}

struct CheckMetrics {
  double rmse_mg = 0.0, msll = 0.0, coverage_95 = 0.0;
  std::size_t n = 0;
};

CheckMetrics check_model(const GpModel& model, const std::vector<Trial>& data) {
  double ym = 0.0, yv = 0.0;
  for (const auto& t : model.trials()) ym += t.outcome_mg;
  ym /= static_cast<double>(model.trials().size());
  for (const auto& t : model.trials()) yv += (t.outcome_mg - ym) * (t.outcome_mg - ym);
  yv = std::max(yv / static_cast<double>(model.trials().size()), 1e-12);
  const double log2pi = std::log(2.0 * std::numbers::pi);
  CheckMetrics c;
  c.n = data.size();
  std::size_t inside = 0;
  for (const auto& t : data) {
    const Prediction p = model.predict(t.inputs);
    const double e = p.mean_mg - t.outcome_mg;
    c.rmse_mg += e * e;
    const double mu = p.gaussian_mean_mg, s = std::max(p.gaussian_std_mg, 1e-12);
    double nlp;
    if (t.outcome_mg <= 0.0) {
      nlp = -std::log(std::max(0.5 * std::erfc(mu / s / std::numbers::sqrt2), 1e-300));
    } else {
      const double z = (t.outcome_mg - mu) / s;
      nlp = 0.5 * (log2pi + 2.0 * std::log(s) + z * z);
    }
    const double triv =
        0.5 * (log2pi + std::log(yv) + (t.outcome_mg - ym) * (t.outcome_mg - ym) / yv);
    c.msll += nlp - triv;
    const double lo = std::max(0.0, mu - 1.959964 * s), hi = mu + 1.959964 * s;
    if (t.outcome_mg >= lo && t.outcome_mg <= hi) ++inside;
  }
  const auto n = static_cast<double>(data.size());
  c.rmse_mg = std::sqrt(c.rmse_mg / n);
  c.msll /= n;
  c.coverage_95 = static_cast<double>(inside) / n;
  return c;
}

struct Options {
  std::string kind, data, out, kernel = "se", mean = "sigmoid", noise = "auto", model, at, fix,
                               bounds, transfer_from;
  std::string objective = "min-std";
  int restarts = 6;
  double target_mg = 0.0, tolerance_mg = 1.0;
  bool json = false;
};

}  // namespace

std::map<std::string, double> parse_assignments(std::string_view text, std::string_view option) {
  std::map<std::string, double> out;
  const std::string opt(option);
  if (text.empty()) return out;
  for (auto item : split_commas(text)) {
    const auto eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      throw UsageError(opt + ": '" + std::string(item) + "' is not name=value");
    }
    const std::string name(item.substr(0, eq));
    out[name] = parse_number(item.substr(eq + 1), opt + " " + name);
  }
  return out;
}

void add_gpr_commands(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* model = app.add_subcommand(
      "model", "GPR models of scooping and pouring: fit, predict, invert, check");
  model->require_subcommand(1);

  CLI::App* fit =
      model->add_subcommand("fit", "Fit a model to trials in a CSV file and write it as JSON");
  fit->add_option("--kind", o->kind,
                  "scoop (score,container_mg -> scooped_mg) or pour (angle_deg,accel,inscoop_mg -> "
                  "poured_mg)")
      ->required();
  fit->add_option("--data", o->data, "CSV with a header; other columns are ignored")->required();
  fit->add_option("--out", o->out, "model file to write (atomically)")->required();
  fit->add_option("--kernel", o->kernel, "se or matern52")->capture_default_str();
  fit->add_option("--mean", o->mean, "sigmoid, constant or zero")->capture_default_str();
  fit->add_option("--noise", o->noise, "auto, homoscedastic or heteroscedastic")
      ->capture_default_str();
  fit->add_option("--restarts", o->restarts, "optimisations from spread starting points")
      ->capture_default_str();
  fit->add_option("--transfer-from", o->transfer_from,
                  "model files of other materials (FILE,...; same kind, kernel and mean): their "
                  "hyperparameters become the fit's prior and first start (for few trials)");
  fit->callback([o] {
    const ModelSpec spec = spec_for_kind(o->kind);
    ModelChoices choices;
    choices.kernel = kernel_from_string(o->kernel);
    choices.mean = mean_from_string(o->mean);
    if (!o->transfer_from.empty()) {
      std::vector<GpModel> sources;
      std::vector<TransferSource> names;
      for (auto file : split_commas(o->transfer_from)) {
        sources.push_back(load_model(std::string(file)));
        if (sources.back().spec().kind != spec.kind)
          throw UsageError("--transfer-from: " + std::string(file) + " is a " +
                           sources.back().spec().kind + " model, not " + spec.kind);
        names.push_back(
            {std::filesystem::path(file).stem().string(), sources.back().trials().size()});
      }
      std::vector<const GpModel*> pointers;
      for (const auto& m : sources) pointers.push_back(&m);
      choices.transfer = learn_transfer_prior(pointers, names);
    }
    FitOptions fo;
    if (o->restarts < 1) throw UsageError("--restarts must be at least 1");
    fo.starts = o->restarts;
    if (o->noise == "auto") {
      fo.noise = NoiseChoice::kAuto;
    } else {
      fo.noise = noise_from_string(o->noise) == NoiseKind::kLogLinear
                     ? NoiseChoice::kHeteroscedastic
                     : NoiseChoice::kHomoscedastic;
    }
    const GpModel m = GpModel::fit(spec, read_trials_csv(o->data, spec), choices, fo);
    save_model(m, o->out);
    fmt::print(
        "trials: {}\nunique_inputs: {}\nlog_marginal_likelihood: {:.6f}\ntermination: {}\nnoise: "
        "{}\nwritten: {}\n",
        m.trials().size(), m.groups().size(), m.log_marginal_likelihood(),
        m.fit_report().termination, to_string(m.structure().noise), o->out);
    if (m.transfer()) fmt::print("transferred_from: {}\n", m.transfer()->describe());
  });

  CLI::App* predict =
      model->add_subcommand("predict", "Predicted mean and standard deviation at one input");
  predict->add_option("--model", o->model, "model file")->required();
  predict->add_option("--at", o->at, "inputs: name=value,...")->required();
  predict->add_flag("--json", o->json, "print JSON");
  predict->callback([o] {
    const GpModel m = load_model(o->model);
    const Prediction p = m.predict(inputs_from(m.spec(), parse_assignments(o->at, "--at")));
    if (o->json) {
      fmt::print("{}\n", nlohmann::json{{"mean_mg", p.mean_mg}, {"std_mg", p.std_mg}}.dump());
    } else {
      fmt::print("mean_mg: {:.4f}\nstd_mg: {:.4f}\n", p.mean_mg, p.std_mg);
    }
  });

  CLI::App* invert = model->add_subcommand(
      "invert", "Inputs that reach a target outcome with the least uncertainty");
  invert->add_option("--model", o->model, "model file")->required();
  invert->add_option("--target", o->target_mg, "desired outcome (mg)")->required();
  invert->add_option("--fix", o->fix, "uncontrollable inputs: name=value,...")->required();
  invert->add_option("--bounds", o->bounds, "bounds of controllable inputs: name=lo:hi,...");
  invert->add_option("--objective", o->objective, "min-std (the paper) or max-probability")
      ->capture_default_str();
  invert->add_option("--tolerance", o->tolerance_mg, "max-probability: half-width in mg")
      ->capture_default_str();
  invert->add_flag("--json", o->json, "print JSON");
  invert->callback([o] {
    const GpModel m = load_model(o->model);
    InverseRequest r;
    r.target_mg = o->target_mg;
    r.fixed = parse_assignments(o->fix, "--fix");
    r.bounds = parse_bounds(o->bounds);
    if (o->objective == "max-probability") {
      r.objective = InverseObjective::kMaximiseProbabilityWithinTolerance;
    } else if (o->objective != "min-std") {
      throw UsageError("--objective: '" + o->objective + "' (expected min-std or max-probability)");
    }
    if (!(o->tolerance_mg > 0.0)) throw UsageError("--tolerance must be positive");
    r.tolerance_mg = o->tolerance_mg;
    const InverseResult res = solve_inverse(m, r);
    if (o->json) {
      nlohmann::json j;
      for (std::size_t i = 0; i < res.inputs.size(); ++i)
        j[m.spec().input_names[i]] = res.inputs[i];
      j["mean_mg"] = res.mean_mg;
      j["std_mg"] = res.std_mg;
      j["residual_mg"] = res.residual_mg;
      j["reachable"] = res.reachable;
      j["closest_reachable_mg"] = res.closest_reachable_mg;
      j["probability_within_tolerance"] = res.probability_within_tolerance;
      fmt::print("{}\n", j.dump());
    } else {
      for (std::size_t i = 0; i < res.inputs.size(); ++i)
        fmt::print("{}: {:.6g}\n", m.spec().input_names[i], res.inputs[i]);
      fmt::print("mean_mg: {:.4f}\nstd_mg: {:.4f}\nresidual_mg: {:.4g}\nreachable: {}\n",
                 res.mean_mg, res.std_mg, res.residual_mg, res.reachable ? "yes" : "no");
      if (!res.reachable) fmt::print("closest_reachable_mg: {:.4f}\n", res.closest_reachable_mg);
    }
  });

  CLI::App* check =
      model->add_subcommand("check", "RMSE, mean standardised log loss and 95 % coverage on data");
  check->add_option("--model", o->model, "model file")->required();
  check->add_option("--data", o->data, "CSV with the model's columns")->required();
  check->add_flag("--json", o->json, "print JSON");
  check->callback([o] {
    const GpModel m = load_model(o->model);
    const CheckMetrics c = check_model(m, read_trials_csv(o->data, m.spec()));
    if (o->json) {
      nlohmann::json j{
          {"n", c.n}, {"rmse_mg", c.rmse_mg}, {"msll", c.msll}, {"coverage_95", c.coverage_95}};
      if (m.transfer()) {
        nlohmann::json sources = nlohmann::json::array();
        for (const auto& src : m.transfer()->sources)
          sources.push_back({{"name", src.name}, {"trials", src.trials}});
        j["transferred_from"] = sources;
      }
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("n: {}\nrmse_mg: {:.4f}\nmsll: {:.4f}\ncoverage_95: {:.3f}\n", c.n, c.rmse_mg,
                 c.msll, c.coverage_95);
      if (m.transfer()) fmt::print("transferred_from: {}\n", m.transfer()->describe());
    }
  });
}

}  // namespace granular::gpr
