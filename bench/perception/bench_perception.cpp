// Time per 640x480 frame of the perception pipeline (goal: under 20 ms on one core).
// Scenes come from the test generator (tests/perception/scene.hpp): floor, rim, glare,
// gradient, shadow, noise and material in known shapes.
#include <benchmark/benchmark.h>

#include "granular/perception/analysis.hpp"
#include "scene.hpp"

namespace gp = granular::perception;
using gp::testing::Scene;
using gp::testing::Shape;
using Kind = Shape::Kind;

namespace {

Scene spread_scene() {
  Scene s;
  s.shapes = {{Kind::disk, {-14, 10}, 9.0, {}, 0.3},
              {Kind::disk, {12, -12}, 10.0, {}, 0.3},
              {Kind::rectangle, {0, 2}, 0, {22, 3}, 0.3},
              {Kind::disk, {-25, -12}, 5.0, {}, 0.3}};
  return s;
}

Scene even_layer_scene() {
  Scene s;
  s.shapes = {{Kind::disk, {0, 0}, 40.0, {}, 0.2}};
  return s;
}

void run_analysis(benchmark::State& state, const Scene& scene) {
  const cv::Mat image = scene.render();
  const auto calibration = gp::default_sim_calibration();
  for (auto _ : state) {
    auto a = gp::analyse(image, 1500.0, 1.5, calibration);
    benchmark::DoNotOptimize(a.score.score);
  }
}

void BM_AnalyseSpreadPatches(benchmark::State& state) {
  run_analysis(state, spread_scene());
}
void BM_AnalyseEvenLayer(benchmark::State& state) {
  run_analysis(state, even_layer_scene());
}

void BM_DetectContainer(benchmark::State& state) {
  const cv::Mat image = spread_scene().render();
  for (auto _ : state) benchmark::DoNotOptimize(gp::detect_container(image).radius_px);
}

void BM_SegmentOnly(benchmark::State& state) {
  const cv::Mat image = spread_scene().render();
  const auto calibration = gp::default_sim_calibration();
  for (auto _ : state)
    benchmark::DoNotOptimize(gp::segment_material(image, calibration).material_pixels);
}

}  // namespace

BENCHMARK(BM_AnalyseSpreadPatches)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AnalyseEvenLayer)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SegmentOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectContainer)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
