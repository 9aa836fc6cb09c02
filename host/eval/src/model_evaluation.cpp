#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "granular/common/errors.hpp"
#include "granular/eval/report.hpp"

namespace granular::eval {

namespace {

using store::TrialKind;
using store::TrialRecord;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Split {
  std::vector<TrialRecord> train, test;
};

Split split(std::vector<TrialRecord> all, std::string& note, const char* kind) {
  Split s;
  for (auto& t : all) (t.training ? s.train : s.test).push_back(std::move(t));
  if (s.test.size() < 5 && s.train.size() >= 8) {
    const std::size_t keep = s.train.size() * 3 / 4;
    s.test.assign(s.train.begin() + static_cast<std::ptrdiff_t>(keep), s.train.end());
    s.train.resize(keep);
    note += fmt::format("{}: the last quarter of the training trials ({}); ", kind, s.test.size());
  } else {
    note += fmt::format("{}: the {} trials of the bench's dispenses; ", kind, s.test.size());
  }
  return s;
}

/// A store file in the temp directory that is removed with its WAL when done.
class ScratchStore {
 public:
  ScratchStore() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            fmt::format("granular-eval-{}-{}.sqlite", ::getpid(), counter++);
    remove();
    store_ = std::make_unique<store::TrialStore>(path_);
  }
  ~ScratchStore() {
    store_.reset();
    remove();
  }
  ScratchStore(const ScratchStore&) = delete;
  ScratchStore& operator=(const ScratchStore&) = delete;
  store::TrialStore& get() { return *store_; }

 private:
  void remove() {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"})
      std::filesystem::remove(path_.string() + suffix, ec);
  }
  std::filesystem::path path_;
  std::unique_ptr<store::TrialStore> store_;
};

std::unique_ptr<supervisor::ModelSet> fit(const std::vector<TrialRecord>& scoop,
                                          std::size_t n_scoop, const std::vector<TrialRecord>& pour,
                                          std::size_t n_pour, const supervisor::CellConfig& cell,
                                          const MakeModels& make) {
  ScratchStore scratch;
  for (std::size_t i = 0; i < n_scoop && i < scoop.size(); ++i) {
    TrialRecord t = scoop[i];
    t.dispense_id.reset();
    scratch.get().add_trial(t);
  }
  for (std::size_t i = 0; i < n_pour && i < pour.size(); ++i) {
    TrialRecord t = pour[i];
    t.dispense_id.reset();
    scratch.get().add_trial(t);
  }
  auto models = make(scratch.get(), cell);
  models->refit(scratch.get(), cell.name, cell.material.name);
  return models;
}

std::vector<ModelPoint> predict_scoop(supervisor::ModelSet& models,
                                      const std::vector<TrialRecord>& test) {
  std::vector<ModelPoint> out;
  if (!models.scoop().ready()) return out;
  for (const auto& t : test) {
    if (!store::is_scoop_into_empty(t)) continue;  // what the model predicts (records.hpp)
    const auto& scoop = t.get<store::ScoopTrial>();
    const auto p = models.scoop().predict_inputs(supervisor::scoop_view_of(scoop));
    out.push_back({scoop.scooped_mg, p.mean_mg, p.sd_mg});
  }
  return out;
}

std::vector<ModelPoint> predict_pour(supervisor::ModelSet& models,
                                     const std::vector<TrialRecord>& test) {
  std::vector<ModelPoint> out;
  if (!models.pour().ready()) return out;
  for (const auto& t : test) {
    const auto* pour = t.get_if<store::PourTrial>();
    if (!pour) continue;
    const auto p = models.pour().predict(
        supervisor::PourParams{pour->angle_deg, pour->accel_factor}, pour->inscoop_mg);
    out.push_back({pour->poured_mg, p.mean_mg, p.sd_mg});
  }
  return out;
}

double rmse(const std::vector<ModelPoint>& points) {
  if (points.empty()) return kNaN;
  double s = 0;
  for (const auto& p : points) s += (p.predicted_mg - p.actual_mg) * (p.predicted_mg - p.actual_mg);
  return std::sqrt(s / static_cast<double>(points.size()));
}

double mean_sd(const std::vector<ModelPoint>& points) {
  if (points.empty()) return kNaN;
  double s = 0;
  for (const auto& p : points) s += p.sd_mg;
  return s / static_cast<double>(points.size());
}

}  // namespace

ModelEvaluation evaluate_models(const store::TrialStore& store, const supervisor::CellConfig& cell,
                                const MakeModels& make_models) {
  ModelEvaluation ev;
  if (!make_models) return ev;
  const auto& material = cell.material.name;
  Split scoop = split(store.trials(TrialKind::scoop, cell.name, material), ev.held_out, "scoop");
  Split pour = split(store.trials(TrialKind::pour, cell.name, material), ev.held_out, "pour");
  if (scoop.train.empty() && pour.train.empty()) return ev;
  {
    auto models =
        fit(scoop.train, scoop.train.size(), pour.train, pour.train.size(), cell, make_models);
    ev.scoop = predict_scoop(*models, scoop.test);
    ev.pour = predict_pour(*models, pour.test);
    ev.scoop_training = static_cast<int>(scoop.train.size());
    ev.pour_training = static_cast<int>(pour.train.size());
  }
  // The learning curve: every trial of the store in the order recorded (training first,
  // then the dispenses' trials, as the models saw them online); the last quarter is held
  // out and models are fitted to the first N of the rest.
  auto all_scoop = store.trials(TrialKind::scoop, cell.name, material);
  auto all_pour = store.trials(TrialKind::pour, cell.name, material);
  const auto hold_out = [](std::vector<TrialRecord>& pool) {
    const std::size_t keep = pool.size() - pool.size() / 4;
    std::vector<TrialRecord> test(pool.begin() + static_cast<std::ptrdiff_t>(keep), pool.end());
    pool.resize(keep);
    return test;
  };
  const auto scoop_test = hold_out(all_scoop);
  const auto pour_test = hold_out(all_pour);
  ev.curve_held_out = fmt::format("the last quarter of the store's trials ({} scoop, {} pour)",
                                  scoop_test.size(), pour_test.size());
  const std::size_t most = std::max(all_scoop.size(), all_pour.size());
  std::vector<std::size_t> sizes{8, 10, 15, 20, 30, 40};
  for (std::size_t n = 60; n < most; n += n < 200 ? 20 : 100) sizes.push_back(n);
  sizes.push_back(most);
  std::size_t previous = 0;
  for (std::size_t n : sizes) {
    if (n > most || n <= previous) continue;
    previous = n;
    auto models = fit(all_scoop, n, all_pour, n, cell, make_models);
    LearningPoint lp;
    lp.training_trials = static_cast<int>(n);
    const auto s = predict_scoop(*models, scoop_test);
    const auto p = predict_pour(*models, pour_test);
    lp.scoop_rmse_mg = rmse(s);
    lp.pour_rmse_mg = rmse(p);
    lp.scoop_mean_sd_mg = mean_sd(s);
    lp.pour_mean_sd_mg = mean_sd(p);
    ev.curve.push_back(lp);
  }
  return ev;
}

std::vector<ScoopModelCheck> check_scoop_models(const store::TrialStore& store,
                                                const supervisor::CellConfig& cell,
                                                const supervisor::CellBackends& backends) {
  std::vector<ScoopModelCheck> out;
  std::string note;
  const Split scoop =
      split(store.trials(TrialKind::scoop, cell.name, cell.material.name), note, "scoop");
  if (scoop.train.empty()) return out;
  for (const auto& [name, make] : backends.scoop_models) {
    auto models = fit(scoop.train, scoop.train.size(), {}, 0, cell, make);
    const std::vector<ModelPoint> points = predict_scoop(*models, scoop.test);
    ScoopModelCheck c;
    c.name = name;
    c.training = static_cast<int>(scoop.train.size());
    c.held_out = static_cast<int>(points.size());
    c.rmse_mg = rmse(points);
    c.mean_sd_mg = mean_sd(points);
    c.held_out_set = note;
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace granular::eval
