// Transfer to a held-out material: within-tolerance rate and mean t_o of gpr dispenses after
// 10, 20 and 100 training cycles of the held-out material, with the models fitted plainly
// and with transfer from the store's other materials (host/adapters
// GprModelSettings::transfer), on the in-process simulated cell. The other materials are
// trained first, each in its own training-seed stream; then, per stage, a copy of that
// store gets the held-out material's first N cycles (the same worlds at every stage) and
// each variant dispenses the same requests (the held-out suite) in a lane of its own.
//
//   build/host/bench/bench_transfer [--heldout heldout/glass_beads_fine]
//       [--sources silica_sand_70mesh,coarse_salt,fine_powder_cohesive,light_flakes]
//       [--source-trials 100] [--stages 10,20,100] [--requests 10] [--test-cycles 30]
//       [--json FILE]
//
// Also the models' RMSE (scoop, pour) on test trials of the held-out material: --test-cycles
// training cycles of it from another seed, in a store of their own.
// Prints one row per stage and variant and then the same as one JSON object (also written
// to --json FILE). Within tolerance: |true dispensed - target| <= 1 mg (the world's truth).
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/eval/simulated_runner.hpp"
#include "granular/eval/suite.hpp"

namespace gsv = granular::supervisor;
namespace ge = granular::eval;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Row {
  int stage = 0;
  bool transfer = false;
  int runs = 0, within = 0, failed = 0;
  double mean_t_o_s = 0.0, mean_abs_error_mg = 0.0, wall_s = 0.0;
  double scoop_rmse_mg = kNaN, pour_rmse_mg = kNaN;  ///< on the held-out material's test trials
  std::string sources;
};

// The models both variants use: a model is fitted from 5 trials on (the product's default
// is 8), so that the 10-cycle stage, whose cycles hold fewer pours and scoops into an empty
// scoop than cycles, has models at all.
granular::adapters::GprModelSettings settings_of(bool transfer) {
  granular::adapters::GprModelSettings s;
  s.min_trials = 5;
  s.transfer = transfer;
  return s;
}

gsv::CellBackends with_models(gsv::CellBackends b, bool transfer) {
  b.make_models = [transfer](const granular::store::TrialStore& store,
                             const gsv::CellConfig& c) -> std::unique_ptr<gsv::ModelSet> {
    return granular::adapters::make_gpr_model_set(store, c, settings_of(transfer));
  };
  return b;
}

ge::SimulatedRunnerOptions runner_options(const std::string& material, const fs::path& store,
                                          const fs::path& lanes, int trials, std::uint64_t seed) {
  ge::SimulatedRunnerOptions o;
  o.material = material;
  o.store_path = store;
  o.lanes_dir = lanes;
  o.train_trials = trials;
  o.train_seed = seed;
  return o;
}

// RMSE of the models' means on the test trials (scoops into an empty scoop, pours).
std::pair<double, double> test_rmse(gsv::ModelSet& models, const granular::store::TrialStore& test,
                                    const gsv::CellConfig& cell) {
  namespace gs = granular::store;
  double scoop = 0.0, pour = 0.0;
  int ns = 0, np = 0;
  for (const auto& t : test.trials(gs::TrialKind::scoop, cell.name, cell.material.name)) {
    if (!gs::is_scoop_into_empty(t) || !models.scoop().ready()) continue;
    const auto& s = t.get<gs::ScoopTrial>();
    scoop += std::pow(models.scoop().predict(s.score, s.container_mg).mean_mg - s.scooped_mg, 2);
    ++ns;
  }
  for (const auto& t : test.trials(gs::TrialKind::pour, cell.name, cell.material.name)) {
    if (!models.pour().ready()) continue;
    const auto& p = t.get<gs::PourTrial>();
    pour += std::pow(
        models.pour().predict({p.angle_deg, p.accel_factor}, p.inscoop_mg).mean_mg - p.poured_mg,
        2);
    ++np;
  }
  return {ns ? std::sqrt(scoop / ns) : kNaN, np ? std::sqrt(pour / np) : kNaN};
}

}  // namespace

int main(int argc, char** argv) {
  std::string heldout = "heldout/glass_beads_fine", json_file;
  std::vector<std::string> sources = {"silica_sand_70mesh", "coarse_salt", "fine_powder_cohesive",
                                      "light_flakes"};
  std::vector<int> stages = {10, 20, 100};
  int source_trials = 100, requests = 10, test_cycles = 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--heldout") {
      heldout = v;
    } else if (k == "--sources") {
      sources = split(v);
    } else if (k == "--source-trials") {
      source_trials = std::stoi(v);
    } else if (k == "--stages") {
      stages.clear();
      for (const auto& s : split(v)) stages.push_back(std::stoi(s));
    } else if (k == "--test-cycles") {
      test_cycles = std::stoi(v);
    } else if (k == "--requests") {
      requests = std::stoi(v);
    } else if (k == "--json") {
      json_file = v;
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const fs::path dir = fs::temp_directory_path() / fmt::format("granular-transfer-{}", ::getpid());
  fs::create_directories(dir);
  const gsv::CellBackends plain_backends = with_models(granular::cell::cell_backends(), false);
  const auto wall = [t0 = std::chrono::steady_clock::now()] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  // The other materials, each trained from its own seed.
  const fs::path others = dir / "others.sqlite";
  for (std::size_t k = 0; k < sources.size(); ++k) {
    ge::SimulatedRunner r(plain_backends, runner_options(sources[k], others, dir / "lanes-src",
                                                         source_trials, 101 + k));
    r.prepare({});
    std::fprintf(stderr, "[%6.0f s] trained %s: %d cycles (%d failed)\n", wall(),
                 r.cell().material.name.c_str(), r.trained_cycles(), r.failed_cycles());
  }

  // Test trials of the held-out material (another training seed): the models' RMSE on them.
  const fs::path test_path = dir / "test.sqlite";
  {
    ge::SimulatedRunner r(plain_backends,
                          runner_options(heldout, test_path, dir / "lanes-test", test_cycles, 977));
    r.prepare({});
  }
  granular::store::TrialStore test_store(test_path);

  // --requests 0: the models' test RMSE only, no dispenses.
  const std::vector<ge::BenchRequest> suite =
      requests > 0 ? ge::heldout_suite(requests) : std::vector<ge::BenchRequest>{};
  std::vector<Row> rows;
  for (int stage : stages) {
    const fs::path store = dir / fmt::format("stage-{}.sqlite", stage);
    fs::copy_file(others, store, fs::copy_options::overwrite_existing);
    for (bool transfer : {false, true}) {
      ge::SimulatedRunner r(
          with_models(granular::cell::cell_backends(), transfer),
          runner_options(heldout, store, dir / fmt::format("lanes-{}-{}", stage, transfer), stage,
                         1));
      const double w0 = wall();
      Row row;
      row.stage = stage;
      row.transfer = transfer;
      try {
        r.prepare({gsv::Strategy::gpr});  // the first variant trains the stage's cycles
      } catch (const granular::CellFault& e) {
        // Both variants of the stage without models: the plain one's training is in the
        // store, and the transfer variant must not train the stage a second time.
        std::fprintf(stderr, "stage %d: %s\n", stage, e.what());
        for (bool t : {false, true}) {
          row.transfer = t;
          row.runs = row.failed = static_cast<int>(suite.size());
          row.sources = "models not ready";
          rows.push_back(row);
        }
        break;
      }
      {
        const auto m =
            granular::adapters::make_gpr_model_set(r.store(), r.cell(), settings_of(transfer));
        if (transfer)
          row.sources = granular::adapters::transfer_summary(m->gpr_pour().model(), true);
        std::tie(row.scoop_rmse_mg, row.pour_rmse_mg) = test_rmse(*m, test_store, r.cell());
      }
      for (const auto& q : suite) {
        ++row.runs;
        try {
          const auto res = r.run(q, gsv::Strategy::gpr, q.seed);
          const double err = res.true_dispensed_mg.value_or(res.dispensed_mg) - q.target_mg;
          row.within += std::abs(err) <= 1.0 ? 1 : 0;
          row.mean_t_o_s += res.t_o_s;
          row.mean_abs_error_mg += std::abs(err);
        } catch (const std::exception& e) {
          ++row.failed;
          std::fprintf(stderr, "stage %d %s request %d failed: %s\n", stage,
                       transfer ? "transfer" : "plain", q.index, e.what());
        }
      }
      const int ok = std::max(1, row.runs - row.failed);
      row.mean_t_o_s /= ok;
      row.mean_abs_error_mg /= ok;
      row.wall_s = wall() - w0;
      std::fprintf(stderr, "[%6.0f s] stage %d %s: %d/%d within, mean t_o %.1f s\n", wall(), stage,
                   transfer ? "transfer" : "plain", row.within, row.runs, row.mean_t_o_s);
      rows.push_back(row);
    }
  }

  std::printf(
      "held-out material %s; other materials %d cycles each; %d requests (held-out "
      "suite)\n",
      heldout.c_str(), source_trials, requests);
  std::printf("%8s %9s %12s %10s %13s %7s %11s %11s\n", "cycles", "models", "within 1 mg",
              "mean t_o", "mean |error|", "failed", "scoop RMSE", "pour RMSE");
  nlohmann::json j = {{"heldout", heldout},
                      {"sources", sources},
                      {"source_cycles", source_trials},
                      {"requests", requests},
                      {"rows", nlohmann::json::array()}};
  for (const Row& r : rows) {
    std::printf("%8d %9s %6d/%-5d %8.1f s %10.3f mg %7d %8.2f mg %8.2f mg\n", r.stage,
                r.transfer ? "transfer" : "plain", r.within, r.runs, r.mean_t_o_s,
                r.mean_abs_error_mg, r.failed, r.scoop_rmse_mg, r.pour_rmse_mg);
    j["rows"].push_back({{"cycles", r.stage},
                         {"transfer", r.transfer},
                         {"runs", r.runs},
                         {"within_tolerance", r.within},
                         {"within_rate", r.runs ? static_cast<double>(r.within) / r.runs : 0.0},
                         {"mean_t_o_s", r.mean_t_o_s},
                         {"mean_abs_error_mg", r.mean_abs_error_mg},
                         {"failed", r.failed},
                         {"scoop_test_rmse_mg", r.scoop_rmse_mg},
                         {"pour_test_rmse_mg", r.pour_rmse_mg},
                         {"transferred_from", r.sources},
                         {"wall_s", r.wall_s}});
  }
  std::printf("%s\n", j.dump().c_str());
  if (!json_file.empty()) std::ofstream(json_file) << j.dump(1) << "\n";
  fs::remove_all(dir);
  return 0;
}
