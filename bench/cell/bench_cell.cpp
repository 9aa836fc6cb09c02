// Speed of the in-process simulated cell (the speed goal in docs/results.md: a 60 s
// dispense simulates in under 0.5 s of wall time): simulated seconds per wall second of
// whole gpr dispenses, a regular case and an edge case, and where the wall time goes: the
// simulated devices (the clock's activities: world, board firmware, robot controller)
// against the host side that waits on them (supervisor, planning, perception and camera
// rendering, GPR, EGM and CAN clients).
//
//   build/host/bench/bench_cell [training_cycles=10] [seeds=3]
//
// Training (the cycles a fresh store collects first) is timed separately. Everything runs
// single-threaded on one VirtualClock, as `granular dispense` does.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <string>

#include "bench_training.hpp"
#include "granular/adapters/gpr_models.hpp"
#include "granular/cell/simulated_cell.hpp"
#include "granular/supervisor/supervisor.hpp"
#include "granular/supervisor/trainer.hpp"

namespace gsv = granular::supervisor;
namespace fs = std::filesystem;
using WallClock = std::chrono::steady_clock;

namespace {

double seconds(WallClock::duration d) {
  return std::chrono::duration<double>(d).count();
}
/// CPU time of this process (the build machine is shared: wall time includes waiting).
double cpu_s() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

struct Totals {
  double sim_s = 0, wall_s = 0, cpu_s = 0, devices_s = 0;
  std::map<std::string, double> per_activity_s;
  int runs = 0, failed = 0;
  void add(double sim, double wall, double cpu,
           const std::vector<granular::Clock::ActivityStats>& stats) {
    sim_s += sim;
    wall_s += wall;
    cpu_s += cpu;
    for (const auto& a : stats) {
      devices_s += seconds(a.wall);
      per_activity_s[a.name] += seconds(a.wall);
    }
    ++runs;
  }
};

void print_totals(const char* label, const Totals& t) {
  if (t.runs == 0 || t.wall_s <= 0) return;
  const double host = t.wall_s - t.devices_s;
  std::printf(
      "%-8s %2d runs (%d failed): %7.1f sim s in %6.2f wall s = %6.1f sim s per wall s; "
      "a 60 s dispense: %.3f s wall\n",
      label, t.runs, t.failed, t.sim_s, t.wall_s, t.sim_s / t.wall_s, 60.0 * t.wall_s / t.sim_s);
  std::printf("         CPU %.2f s = %.1f sim s per CPU s; a 60 s dispense: %.3f s CPU\n", t.cpu_s,
              t.sim_s / t.cpu_s, 60.0 * t.cpu_s / t.sim_s);
  std::printf("         host side %5.1f %% (%.2f s), simulated devices %5.1f %% (%.2f s:",
              100 * host / t.wall_s, host, 100 * t.devices_s / t.wall_s, t.devices_s);
  for (const auto& [name, s] : t.per_activity_s) std::printf(" %s %.2f s", name.c_str(), s);
  std::printf(")\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int cycles = argc > 1 ? std::stoi(argv[1]) : 10;
  const int seeds = argc > 2 ? std::stoi(argv[2]) : 3;
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("granular-bench-cell-{}", ::getpid());
  fs::create_directories(dir);
  const gsv::CellConfig cell = gsv::builtin_simulated_cell();
  const fs::path trained = dir / "trained.sqlite";

  // Training: what a fresh store collects on first use (randomised cycles on fresh worlds).
  Totals training;
  {
    granular::store::TrialStore store(trained);
    granular::bench::train_bench_store(
        cell, store, cycles, [&](int i, granular::cell::SimulatedCell& c, auto&& run) {
          c.clock().set_activity_timing(true);
          const double sim0 = c.clock().now_s(), cpu0 = cpu_s();
          const auto wall0 = WallClock::now();
          try {
            run();
          } catch (const std::exception& e) {
            ++training.failed;
            std::printf("training cycle %d failed: %s\n", i, e.what());
          }
          training.add(c.clock().now_s() - sim0, seconds(WallClock::now() - wall0), cpu_s() - cpu0,
                       c.clock().activity_stats());
        });
  }
  std::printf("in-process cell, %d training cycles then gpr dispenses of 60 mg, seeds 1..%d\n",
              cycles, seeds);
  std::printf("%-8s %7s %4s %8s %8s %8s %9s %9s %8s\n", "case", "source", "seed", "sim_s", "wall_s",
              "cpu_s", "sim/wall", "host %", "result");

  // Regular: plenty of material; edge: a spread-out 1500 mg source (pile strokes first).
  const std::pair<const char*, double> cases[] = {{"regular", 2200.0}, {"edge", 1500.0}};
  std::map<std::string, Totals> totals;
  for (const auto& [label, source] : cases)
    for (int seed = 1; seed <= seeds; ++seed) {
      gsv::SimulatedCellOptions o;
      o.container_mg = source;
      o.seed = static_cast<std::uint64_t>(seed);
      const auto build0 = WallClock::now();
      granular::cell::SimulatedCell c(cell, o);
      const double build_s = seconds(WallClock::now() - build0);
      // Each run on its own copy of the trained store: what one run adds must not change
      // the next (the same request and seed always gives the same run).
      const fs::path run_store = dir / "run.sqlite";
      fs::copy_file(trained, run_store, fs::copy_options::overwrite_existing);
      granular::store::TrialStore store(run_store);
      auto models = granular::adapters::make_gpr_models(store, cell);
      gsv::CellPorts ports = c.ports();
      ports.scoop_model = &models->scoop();
      ports.pour_model = &models->pour();
      gsv::Supervisor sv(c.clock(), c.config(), ports, store);
      c.clock().set_activity_timing(true);
      const double sim0 = c.clock().now_s(), cpu0 = cpu_s();
      const auto wall0 = WallClock::now();
      std::string result;
      bool failed = false;
      try {
        const auto r = sv.dispense({60.0, gsv::Strategy::gpr});
        result = fmt::format("{:+.2f} mg ({})", r.error_mg, gsv::to_string(r.dispense_case));
      } catch (const std::exception& e) {
        failed = true;
        result = fmt::format("failed: {}", e.what());
      }
      const double wall = seconds(WallClock::now() - wall0), sim = c.clock().now_s() - sim0,
                   cpu = cpu_s() - cpu0;
      Totals& t = totals[label];
      t.add(sim, wall, cpu, c.clock().activity_stats());
      t.failed += failed ? 1 : 0;
      double devices = 0;
      for (const auto& a : c.clock().activity_stats()) devices += seconds(a.wall);
      std::printf("%-8s %7.0f %4d %8.1f %8.3f %8.3f %9.1f %8.1f%% %s (cell built in %.3f s)\n",
                  label, source, seed, sim, wall, cpu, sim / wall, 100 * (wall - devices) / wall,
                  result.c_str(), build_s);
      std::fflush(stdout);
    }
  std::printf("\n");
  print_totals("training", training);
  for (const auto& [label, source] : cases) print_totals(label, totals[label]);
  fs::remove_all(dir);
  return 0;
}
