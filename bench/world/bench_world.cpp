// Speed of the world: simulated seconds per wall second for (a) an idle step (the scoop
// away from the material, what most of a dispense is), (b) a scoop stroke through 3000 mg,
// (c) the camera render. The in-process cell needs a 60 s dispense in < 0.5 s wall.
#include <benchmark/benchmark.h>

#include "granular/world/scripted_tool.hpp"

namespace gw = granular::world;
using namespace std::chrono_literals;

static gw::WorldConfig cell(double mass_mg) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = mass_mg;
  return c;
}

// 60 s of 4 ms steps (+ 1 kHz scale samples), scoop parked above the container.
static void BM_IdleMinute(benchmark::State& state) {
  const auto c = cell(2000.0);
  for (auto _ : state) {
    gw::World w(c, 1);
    const auto pose = gw::scoop_pose_with_lip_at(
        c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60), 0, 0, c.scoop);
    gw::ScriptedTool tool(w, pose);
    tool.hold(60.0);
    benchmark::DoNotOptimize(w.mass_in_source_mg());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      60.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IdleMinute)->Unit(benchmark::kMillisecond);

// One scoop stroke (about 4 s simulated) from 3000 mg, lift and pour.
static void BM_ScoopAndPour(benchmark::State& state) {
  const auto c = cell(3000.0);
  double simulated_s = 0.0;
  for (auto _ : state) {
    gw::World w(c, 2);
    const auto pose = gw::scoop_pose_with_lip_at(
        c.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60), 0, 0, c.scoop);
    gw::ScriptedTool tool(w, pose);
    gw::scoop_stroke(tool, c, {0.5, 0.0}, {30.5, 0.0});
    gw::pour_into_target(tool, c, 40.0, 300.0);
    simulated_s += std::chrono::duration<double>(tool.now()).count();
    benchmark::DoNotOptimize(w.mass_in_target_mg());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ScoopAndPour)->Unit(benchmark::kMillisecond);

static void BM_RenderCamera(benchmark::State& state) {
  gw::World w(cell(2000.0), 3);
  for (auto _ : state) benchmark::DoNotOptimize(w.render_camera_bgr(0ns));
}
BENCHMARK(BM_RenderCamera)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
