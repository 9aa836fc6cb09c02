// Mean t_o of the gpr, baseline and oracle strategies on the same requests and seeds on the
// in-process simulated cell (the strategy goals in docs/results.md: gpr >= 60 % faster than
// baseline, within 1.5x of oracle), with accuracy by the world's truth and the wall time
// per simulated minute.
//
//   build/host/bench/bench_strategies [training_cycles=40] [seeds=2]
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "bench_training.hpp"
#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/supervisor/trainer.hpp"

namespace gsv = granular::supervisor;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const int cycles = argc > 1 ? std::stoi(argv[1]) : 40;
  const int seeds = argc > 2 ? std::stoi(argv[2]) : 2;
  const fs::path dir = fs::temp_directory_path() / fmt::format("granular-bench-{}", ::getpid());
  fs::create_directories(dir);
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();

  // One training set for everybody.
  const fs::path trained = dir / "trained.sqlite";
  {
    granular::store::TrialStore store(trained);
    granular::bench::train_bench_store(
        cell, store, cycles, [](int, granular::cell::SimulatedCell&, auto&& run) { run(); });
  }
  std::printf("trained on %d randomised cycles\n", cycles);
  std::printf("%-9s %6s %7s %6s %8s %8s %9s\n", "strategy", "target", "source", "seed", "t_o_s",
              "err_mg", "wall/min");

  const double targets[] = {30, 60, 100, 150, 200};
  const double sources[] = {1200, 2000, 2800, 4000};
  double mean_t_o[3] = {0, 0, 0};
  int within[3] = {0, 0, 0}, runs[3] = {0, 0, 0};
  const gsv::Strategy strategies[] = {gsv::Strategy::gpr, gsv::Strategy::baseline,
                                      gsv::Strategy::oracle};
  for (int k = 0; k < 3; ++k) {
    const fs::path path = dir / fmt::format("{}.sqlite", gsv::to_string(strategies[k]));
    fs::copy_file(trained, path, fs::copy_options::overwrite_existing);
    granular::store::TrialStore store(path);
    auto models = granular::adapters::make_gpr_models(store, cell);
    for (double source : sources)
      for (double target : targets)
        for (int seed = 1; seed <= seeds; ++seed) {
          gsv::SimulatedCellOptions o;
          o.container_mg = source;
          o.seed = static_cast<std::uint64_t>(seed);
          granular::cell::SimulatedCell c(cell, o);
          gsv::CellPorts ports = c.ports();
          ports.scoop_model = &models->scoop();
          ports.pour_model = &models->pour();
          gsv::Supervisor sv(c.clock(), c.config(), ports, store);
          const auto wall0 = std::chrono::steady_clock::now();
          const double sim0 = c.clock().now_s();
          try {
            const auto r = sv.dispense({target, strategies[k]});
            const double wall =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
            const double err = *r.true_dispensed_mg - target;
            mean_t_o[k] += r.t_o_s;
            within[k] += std::abs(err) <= 1.0;
            ++runs[k];
            std::printf("%-9s %6.0f %7.0f %6d %8.1f %+8.3f %8.2fs\n", gsv::to_string(strategies[k]),
                        target, source, seed, r.t_o_s, err,
                        wall / ((c.clock().now_s() - sim0) / 60.0));
          } catch (const std::exception& e) {
            ++runs[k];
            std::printf("%-9s %6.0f %7.0f %6d FAILED: %s\n", gsv::to_string(strategies[k]), target,
                        source, seed, e.what());
          }
          std::fflush(stdout);
        }
  }
  for (int k = 0; k < 3; ++k) mean_t_o[k] /= std::max(1, runs[k]);
  std::printf("\nmean t_o: gpr %.1f s, baseline %.1f s, oracle %.1f s\n", mean_t_o[0], mean_t_o[1],
              mean_t_o[2]);
  std::printf(
      "gpr faster than baseline by %.1f %% (goal >= 60 %%); gpr / oracle = %.2f (goal <= 1.5)\n",
      100.0 * (1.0 - mean_t_o[0] / mean_t_o[1]), mean_t_o[0] / mean_t_o[2]);
  std::printf("within +/-1 mg by the world's truth: gpr %d/%d, baseline %d/%d, oracle %d/%d\n",
              within[0], runs[0], within[1], runs[1], within[2], runs[2]);
  fs::remove_all(dir);
  return 0;
}
