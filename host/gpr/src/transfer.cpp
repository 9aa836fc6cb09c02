#include "granular/gpr/transfer.hpp"

#include <fmt/format.h>
#include <cmath>

#include "granular/common/errors.hpp"
#include "granular/gpr/gp_model.hpp"

namespace granular::gpr {

std::vector<bool> inputs_in_own_scale(const ModelSpec& spec) {
  std::vector<bool> out;
  for (const auto& name : spec.input_names) out.push_back(name.ends_with("_mg"));
  return out;
}

namespace {

ModelStructure homoscedastic(ModelStructure s) {
  s.noise = NoiseKind::kHomoscedastic;
  return s;
}

// Index of the first mean parameter in the packed vector of a homoscedastic structure.
Eigen::Index mean_offset(std::size_t d) {
  return static_cast<Eigen::Index>(2 + d);
}

// The part of a scaling the portable form undoes: the inputs kept in their own scale
// (masses) get scale 1 and offset 0, so their scaled parameters pass through unchanged.
Scaling physical_part(Scaling sc, const std::vector<bool>& in_own_scale) {
  for (std::size_t j = 0; j < in_own_scale.size(); ++j) {
    if (!in_own_scale[j]) continue;
    sc.x_scale[static_cast<Eigen::Index>(j)] = 1.0;
    sc.x_offset[static_cast<Eigen::Index>(j)] = 0.0;
  }
  return sc;
}

// A model's hyperparameters in the portable form (transfer.hpp).
Eigen::VectorXd portable(const GpModel& m) {
  const ModelStructure s = homoscedastic(m.structure());
  Hyperparameters h = m.hyperparameters();
  h.noise_slopes.resize(0);
  Eigen::VectorXd t = pack(s, h);
  const Scaling sc = physical_part(m.scaling(), inputs_in_own_scale(m.spec()));
  const auto d = static_cast<std::size_t>(h.length_scales.size());
  for (std::size_t j = 0; j < d; ++j)
    t[static_cast<Eigen::Index>(1 + j)] += std::log(sc.x_scale[static_cast<Eigen::Index>(j)]);
  if (s.mean.kind == MeanKind::kSigmoid) {
    const Eigen::Index k = mean_offset(d), i = static_cast<Eigen::Index>(s.mean.input_index);
    t[k + 1] = t[k + 1] / sc.x_scale[i];
    t[k + 2] = sc.x_offset[i] + t[k + 2] * sc.x_scale[i];
  }
  return t;
}

}  // namespace

TransferPrior learn_transfer_prior(const std::vector<const GpModel*>& models,
                                   const std::vector<TransferSource>& sources,
                                   const TransferFloors& floors) {
  if (models.empty()) throw UsageError("transfer: no source models");
  if (sources.size() != models.size())
    throw UsageError("transfer: one source name per source model");
  const GpModel& first = *models.front();
  TransferPrior p;
  p.sources = sources;
  p.structure = homoscedastic(first.structure());
  p.input_count = first.spec().input_count();
  p.in_own_scale = inputs_in_own_scale(first.spec());
  for (const GpModel* m : models) {
    if (m->spec().kind != first.spec().kind || m->structure().kernel != p.structure.kernel ||
        m->structure().mean.kind != p.structure.mean.kind ||
        m->structure().mean.input_index != p.structure.mean.input_index) {
      throw UsageError("transfer: the source models differ in kind, kernel or mean function");
    }
  }
  const auto n = static_cast<double>(models.size());
  const Eigen::Index size = portable(first).size();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(size), sum2 = Eigen::VectorXd::Zero(size);
  double x_scale_sum = 0.0;
  const auto mean_input = static_cast<Eigen::Index>(p.structure.mean.input_index);
  for (const GpModel* m : models) {
    const Eigen::VectorXd t = portable(*m);
    sum += t;
    sum2 += t.cwiseProduct(t);
    if (p.structure.mean.kind == MeanKind::kSigmoid)
      x_scale_sum += physical_part(m->scaling(), p.in_own_scale).x_scale[mean_input];
  }
  p.centre = sum / n;
  const Eigen::VectorXd variance = (sum2 / n - p.centre.cwiseProduct(p.centre)).cwiseMax(0.0);
  Eigen::VectorXd floor = Eigen::VectorXd::Constant(size, floors.log_parameter);
  const Eigen::Index k = mean_offset(p.input_count);
  if (p.structure.mean.kind == MeanKind::kConstant) {
    floor[k] = floors.mean_height;
  } else if (p.structure.mean.kind == MeanKind::kSigmoid) {
    floor[k] = floors.mean_height;
    floor[k + 1] = floors.mean_slope * std::max(std::abs(p.centre[k + 1]), 1e-9);
    floor[k + 2] = floors.mean_midpoint * x_scale_sum / n;
  }
  p.spread = (floor.cwiseProduct(floor) + variance).cwiseSqrt();
  return p;
}

ParameterPrior TransferPrior::packed_for(const Scaling& own_scaling) const {
  const Scaling scaling = physical_part(own_scaling, in_own_scale);
  ParameterPrior out{centre, spread};
  for (std::size_t j = 0; j < input_count; ++j)
    out.mean[static_cast<Eigen::Index>(1 + j)] -=
        std::log(scaling.x_scale[static_cast<Eigen::Index>(j)]);
  if (structure.mean.kind == MeanKind::kSigmoid) {
    const Eigen::Index k = mean_offset(input_count);
    const auto i = static_cast<Eigen::Index>(structure.mean.input_index);
    out.mean[k + 1] = centre[k + 1] * scaling.x_scale[i];
    out.sd[k + 1] = spread[k + 1] * scaling.x_scale[i];
    out.mean[k + 2] = (centre[k + 2] - scaling.x_offset[i]) / scaling.x_scale[i];
    out.sd[k + 2] = spread[k + 2] / scaling.x_scale[i];
  }
  return out;
}

Hyperparameters TransferPrior::initial_for(const Scaling& scaling) const {
  return unpack(structure, input_count, packed_for(scaling).mean);
}

std::string TransferPrior::describe() const {
  std::string out;
  for (const TransferSource& s : sources)
    out += fmt::format("{}{} ({} trials)", out.empty() ? "" : ", ", s.name, s.trials);
  return out;
}

}  // namespace granular::gpr
