#include "granular/gpr/model_file.hpp"

#include <unistd.h>
#include <fstream>
#include <sstream>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::gpr {

namespace {
using nlohmann::json;

json to_array(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

const json& field(const json& j, const std::string& name, const std::string& path) {
  if (!j.is_object() || !j.contains(name))
    throw UsageError("model file: missing field '" + path + name + "'");
  return j.at(name);
}
double number(const json& j, const std::string& name, const std::string& path) {
  const json& v = field(j, name, path);
  if (!v.is_number()) throw UsageError("model file: field '" + path + name + "' must be a number");
  return v.get<double>();
}
std::string text(const json& j, const std::string& name, const std::string& path) {
  const json& v = field(j, name, path);
  if (!v.is_string()) throw UsageError("model file: field '" + path + name + "' must be a string");
  return v.get<std::string>();
}
Eigen::VectorXd vector(const json& j, const std::string& name, const std::string& path) {
  const json& v = field(j, name, path);
  if (!v.is_array()) throw UsageError("model file: field '" + path + name + "' must be an array");
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number())
      throw UsageError("model file: field '" + path + name + "' must hold numbers");
    out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
  }
  return out;
}
}  // namespace

json model_to_json(const GpModel& model) {
  const auto& h = model.hyperparameters();
  const auto& s = model.scaling();
  const auto& st = model.structure();
  json trials = json::array();
  for (const auto& t : model.trials()) {
    json row = t.inputs;
    row.push_back(t.outcome_mg);
    trials.push_back(row);
  }
  const auto& r = model.fit_report();
  json out{{"format", "granular-gpr-model"},
           {"version", kModelFileVersion},
           {"kind", model.spec().kind},
           {"inputs", model.spec().input_names},
           {"output", model.spec().output_name},
           {"kernel", std::string(to_string(st.kernel))},
           {"mean",
            {{"kind", std::string(to_string(st.mean.kind))},
             {"input", model.spec().input_names[st.mean.input_index]}}},
           {"noise", std::string(to_string(st.noise))},
           {"hyperparameters",
            {{"signal_variance", h.signal_variance},
             {"length_scales", to_array(h.length_scales)},
             {"noise_variance", h.noise_variance},
             {"noise_slopes", to_array(h.noise_slopes)},
             {"mean_parameters", to_array(h.mean_parameters)}}},
           {"scaling",
            {{"x_offset", to_array(s.x_offset)},
             {"x_scale", to_array(s.x_scale)},
             {"y_offset", s.y_offset},
             {"y_scale", s.y_scale}}},
           {"fit",
            {{"log_marginal_likelihood", model.log_marginal_likelihood()},
             {"termination", r.termination},
             {"evaluations", r.evaluations},
             {"starts", r.starts}}},
           {"trials", trials}};
  if (const auto& t = model.transfer()) {
    json sources = json::array();
    for (const auto& src : t->sources)
      sources.push_back({{"name", src.name}, {"trials", src.trials}});
    out["transfer"] = {
        {"sources", sources}, {"centre", to_array(t->centre)}, {"spread", to_array(t->spread)}};
  }
  return out;
}

GpModel model_from_json(const json& j) {
  if (!j.is_object()) throw UsageError("model file: not a JSON object");
  if (text(j, "format", "") != "granular-gpr-model")
    throw UsageError("model file: format is not granular-gpr-model");
  const json& version = field(j, "version", "");
  if (!version.is_number_integer() || version.get<int>() != kModelFileVersion) {
    throw UsageError("model file: version " + version.dump() +
                     " is not supported (this program reads version " +
                     std::to_string(kModelFileVersion) + ")");
  }
  ModelSpec spec = spec_for_kind(text(j, "kind", ""));
  const json& inputs = field(j, "inputs", "");
  if (inputs != json(spec.input_names))
    throw UsageError("model file: field 'inputs' does not match a " + spec.kind + " model");
  if (text(j, "output", "") != spec.output_name)
    throw UsageError("model file: field 'output' does not match a " + spec.kind + " model");
  ModelStructure st;
  st.kernel = kernel_from_string(text(j, "kernel", ""));
  const json& mean = field(j, "mean", "");
  st.mean.kind = mean_from_string(text(mean, "kind", "mean."));
  st.mean.input_index = spec.input_index(text(mean, "input", "mean."));
  st.noise = noise_from_string(text(j, "noise", ""));
  const json& hj = field(j, "hyperparameters", "");
  Hyperparameters h;
  h.signal_variance = number(hj, "signal_variance", "hyperparameters.");
  h.length_scales = vector(hj, "length_scales", "hyperparameters.");
  h.noise_variance = number(hj, "noise_variance", "hyperparameters.");
  h.noise_slopes = vector(hj, "noise_slopes", "hyperparameters.");
  h.mean_parameters = vector(hj, "mean_parameters", "hyperparameters.");
  const json& sj = field(j, "scaling", "");
  Scaling s;
  s.x_offset = vector(sj, "x_offset", "scaling.");
  s.x_scale = vector(sj, "x_scale", "scaling.");
  s.y_offset = number(sj, "y_offset", "scaling.");
  s.y_scale = number(sj, "y_scale", "scaling.");
  const json& fj = field(j, "fit", "");
  FitReport report;
  report.termination = text(fj, "termination", "fit.");
  report.evaluations = static_cast<int>(number(fj, "evaluations", "fit."));
  report.starts = static_cast<int>(number(fj, "starts", "fit."));
  report.noise = st.noise;
  const json& tj = field(j, "trials", "");
  if (!tj.is_array()) throw UsageError("model file: field 'trials' must be an array");
  std::vector<Trial> trials;
  for (std::size_t i = 0; i < tj.size(); ++i) {
    const json& row = tj[i];
    if (!row.is_array() || row.size() != spec.input_count() + 1) {
      throw UsageError("model file: trials[" + std::to_string(i) + "] must hold " +
                       std::to_string(spec.input_count() + 1) + " numbers");
    }
    Trial t;
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (!row[c].is_number())
        throw UsageError("model file: trials[" + std::to_string(i) + "] must hold numbers");
      if (c < spec.input_count()) {
        t.inputs.push_back(row[c].get<double>());
      } else {
        t.outcome_mg = row[c].get<double>();
      }
    }
    trials.push_back(std::move(t));
  }
  if (trials.empty()) throw UsageError("model file: field 'trials' is empty");
  // Optional: the prior of a model transferred from other materials (transfer.hpp).
  std::optional<TransferPrior> transfer;
  if (j.contains("transfer")) {
    const json& xj = j.at("transfer");
    TransferPrior t;
    t.structure = st;
    t.structure.noise = NoiseKind::kHomoscedastic;
    t.input_count = spec.input_count();
    t.in_own_scale = inputs_in_own_scale(spec);
    t.centre = vector(xj, "centre", "transfer.");
    t.spread = vector(xj, "spread", "transfer.");
    const auto size = static_cast<Eigen::Index>(packed_size(t.structure, t.input_count));
    if (t.centre.size() != size || t.spread.size() != size || !(t.spread.array() > 0.0).all())
      throw UsageError("model file: transfer.centre and transfer.spread must hold " +
                       std::to_string(size) + " numbers (spread positive)");
    const json& sj2 = field(xj, "sources", "transfer.");
    if (!sj2.is_array()) throw UsageError("model file: field 'transfer.sources' must be an array");
    for (const json& src : sj2) {
      const double n = number(src, "trials", "transfer.sources[].");
      if (!(n >= 0.0)) throw UsageError("model file: transfer.sources[].trials must be >= 0");
      t.sources.push_back({text(src, "name", "transfer.sources[]."), static_cast<std::size_t>(n)});
    }
    transfer = std::move(t);
  }
  return GpModel::from_parts(std::move(spec), st, std::move(s), std::move(h), std::move(trials),
                             report, std::move(transfer));
}

void save_model(const GpModel& model, const std::filesystem::path& path) {
  const std::string body = model_to_json(model).dump(1);
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw UsageError("cannot write " + tmp.string());
    out << body << '\n';
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw UsageError("cannot write " + tmp.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw UsageError("cannot write " + path.string() + ": " + ec.message());
  }
}

GpModel load_model(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError("cannot read model file " + path.string());
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw UsageError(path.string() + ": not valid JSON: " + e.what());
  }
  try {
    return model_from_json(j);
  } catch (const UsageError& e) {
    throw UsageError(path.string() + ": " + e.what());
  }
}

}  // namespace granular::gpr
