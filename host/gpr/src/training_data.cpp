#include "granular/gpr/training_data.hpp"

#include <cmath>
#include <map>

#include "granular/common/errors.hpp"

namespace granular::gpr {

std::size_t ModelSpec::input_index(std::string_view name) const {
  for (std::size_t i = 0; i < input_names.size(); ++i) {
    if (input_names[i] == name) return i;
  }
  std::string known;
  for (const auto& n : input_names) known += (known.empty() ? "" : ", ") + n;
  throw UsageError("unknown input '" + std::string(name) + "' for a " + kind +
                   " model (inputs: " + known + ")");
}

ModelSpec spec_for_kind(std::string_view kind) {
  if (kind == "scoop") {
    return ModelSpec{"scoop", {"score", "container_mg"}, {true, false}, "scooped_mg", 0};
  }
  if (kind == "pour") {
    return ModelSpec{
        "pour", {"angle_deg", "accel", "inscoop_mg"}, {true, true, false}, "poured_mg", 0};
  }
  throw UsageError("unknown model kind '" + std::string(kind) + "' (expected scoop or pour)");
}

Scaling Scaling::from_trials(const std::vector<Trial>& trials, bool centre_output) {
  const auto d = static_cast<Eigen::Index>(trials.front().inputs.size());
  const double n = static_cast<double>(trials.size());
  Scaling s;
  s.x_offset = Eigen::VectorXd::Zero(d);
  s.x_scale = Eigen::VectorXd::Zero(d);
  double ym = 0.0, yv = 0.0;
  for (const auto& t : trials) {
    for (Eigen::Index j = 0; j < d; ++j) s.x_offset[j] += t.inputs[static_cast<std::size_t>(j)] / n;
    ym += t.outcome_mg / n;
  }
  for (const auto& t : trials) {
    for (Eigen::Index j = 0; j < d; ++j) {
      const double e = t.inputs[static_cast<std::size_t>(j)] - s.x_offset[j];
      s.x_scale[j] += e * e / n;
    }
    yv += (t.outcome_mg - ym) * (t.outcome_mg - ym) / n;
  }
  for (Eigen::Index j = 0; j < d; ++j) {
    s.x_scale[j] = s.x_scale[j] > 0.0 ? std::sqrt(s.x_scale[j]) : 1.0;
  }
  s.y_offset = centre_output ? ym : 0.0;
  s.y_scale = yv > 0.0 ? std::sqrt(yv) : 1.0;
  return s;
}

Eigen::VectorXd Scaling::scale_inputs(const std::vector<double>& x) const {
  Eigen::VectorXd out(x_offset.size());
  for (Eigen::Index j = 0; j < out.size(); ++j) {
    out[j] = (x[static_cast<std::size_t>(j)] - x_offset[j]) / x_scale[j];
  }
  return out;
}

std::pair<std::size_t, bool> ReplicateGroups::add(const Trial& trial, const Scaling& scaling) {
  const double y = (trial.outcome_mg - scaling.y_offset) / scaling.y_scale;
  for (std::size_t g = 0; g < raw_inputs.size(); ++g) {
    if (raw_inputs[g] == trial.inputs) {
      const auto i = static_cast<Eigen::Index>(g);
      const double n = count[i] + 1.0;
      const double delta = y - mean[i];
      mean[i] += delta / n;
      sum_sq[i] += delta * (y - mean[i]);
      count[i] = n;
      return {g, false};
    }
  }
  const Eigen::Index m = x.rows();
  const Eigen::Index d = scaling.x_offset.size();
  x.conservativeResize(m + 1, d);
  x.row(m) = scaling.scale_inputs(trial.inputs).transpose();
  count.conservativeResize(m + 1);
  mean.conservativeResize(m + 1);
  sum_sq.conservativeResize(m + 1);
  count[m] = 1.0;
  mean[m] = y;
  sum_sq[m] = 0.0;
  raw_inputs.push_back(trial.inputs);
  return {static_cast<std::size_t>(m), true};
}

ReplicateGroups ReplicateGroups::from_trials(const std::vector<Trial>& trials,
                                             const Scaling& scaling) {
  // Group with a map first (O(n log n)), then fill the arrays once.
  std::map<std::vector<double>, std::vector<double>> by_input;
  std::vector<std::vector<double>> order;
  for (const auto& t : trials) {
    auto [it, inserted] = by_input.try_emplace(t.inputs);
    if (inserted) order.push_back(t.inputs);
    it->second.push_back((t.outcome_mg - scaling.y_offset) / scaling.y_scale);
  }
  ReplicateGroups g;
  const auto m = static_cast<Eigen::Index>(order.size());
  const Eigen::Index d = scaling.x_offset.size();
  g.x.resize(m, d);
  g.count.resize(m);
  g.mean.resize(m);
  g.sum_sq.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto& raw = order[static_cast<std::size_t>(i)];
    const auto& ys = by_input[raw];
    g.x.row(i) = scaling.scale_inputs(raw).transpose();
    double mean = 0.0;
    for (double y : ys) mean += y;
    mean /= static_cast<double>(ys.size());
    double ss = 0.0;
    for (double y : ys) ss += (y - mean) * (y - mean);
    g.count[i] = static_cast<double>(ys.size());
    g.mean[i] = mean;
    g.sum_sq[i] = ss;
  }
  g.raw_inputs = std::move(order);
  return g;
}

std::size_t ReplicateGroups::replicated_group_count() const {
  std::size_t k = 0;
  for (Eigen::Index i = 0; i < count.size(); ++i) k += count[i] >= 2.0 ? 1U : 0U;
  return k;
}

}  // namespace granular::gpr
