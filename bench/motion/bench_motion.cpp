// IRB120 inverse kinematics time per pose (nearest in-limit solution and all 8), and the
// planning time of the scoop primitive.
#include <benchmark/benchmark.h>

#include <random>

#include "granular/motion/primitives.hpp"

using namespace granular::motion;

namespace {
std::vector<Eigen::Isometry3d> poses(std::vector<JointsDeg>* seeds) {
  const Irb120 robot;
  std::mt19937 g(5);
  std::vector<Eigen::Isometry3d> out;
  while (out.size() < 1024) {
    JointsDeg q{};
    for (std::size_t i = 0; i < 6; ++i)
      q[i] = std::uniform_real_distribution<double>(robot.limits().min_deg[i],
                                                    robot.limits().max_deg[i])(g);
    if (std::abs(q[4]) < 1) continue;
    out.push_back(robot.forward(q));
    if (seeds) seeds->push_back(q);
  }
  return out;
}
}  // namespace

static void BM_InverseNearest(benchmark::State& state) {
  const Irb120 robot;
  std::vector<JointsDeg> seeds;
  const auto p = poses(&seeds);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(robot.inverse(p[k % p.size()], seeds[k % p.size()]));
    ++k;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_InverseNearest);

static void BM_InverseAll8(benchmark::State& state) {
  const Irb120 robot;
  const auto p = poses(nullptr);
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(robot.inverse_all(p[k++ % p.size()]));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_InverseAll8);

static void BM_Forward(benchmark::State& state) {
  const Irb120 robot;
  JointsDeg q{10, 20, -30, 40, 50, 60};
  for (auto _ : state) {
    q[0] += 1e-9;
    benchmark::DoNotOptimize(robot.forward(q));
  }
}
BENCHMARK(BM_Forward);

static void BM_PlanScoop(benchmark::State& state) {
  const Primitives prims = Primitives::load_default();
  const JointsDeg from = prims.approach(prims.home_joints()).back();
  for (auto _ : state) benchmark::DoNotOptimize(prims.scoop(from, {-2, 0}, {25, 0}, 25).size());
}
BENCHMARK(BM_PlanScoop)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
