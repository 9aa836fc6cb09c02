// Firmware figures: the scale pipeline's cost per ADC sample (host ns; the target's
// instruction count comes from the QEMU bench, see bench/firmware/README.md), and the
// settled-value latency after a step against plain "wait until stable" on the same
// simulated pan, to within 0.1 mg, printed as a ratio (goal >= 2).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/sim/pan_model.hpp"

using namespace granular::firmware;
using granular::firmware::sim::PanModel;
using granular::firmware::sim::PanModelConfig;

namespace {

std::vector<std::int32_t> pan_samples(std::size_t n) {
  PanModelConfig pc;
  PanModel pan(pc);
  std::vector<std::int32_t> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 3000 == 1000) pan.set_load_mg(pan.load_mg() + 40.0);  // steps keep the fit busy
    v[i] = pan.sample_counts((i + 1) * 1000U);
  }
  return v;
}

void BM_PipelinePerAdcSample(benchmark::State& state) {
  const std::vector<std::int32_t> samples = pan_samples(30000);
  ScalePipeline pipeline;
  std::size_t i = 0;
  for (auto _ : state) {
    pipeline.process(samples[i]);
    benchmark::DoNotOptimize(pipeline.reading());
    if (++i == samples.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_PipelinePerAdcSample);

struct Latency {
  double settled_ms = -1.0;
  double stable_ms = -1.0;
};

// Time after the step from which each reading is within tol_mg of the final load and stays
// so until the end (4 s), with its flag (converged / stable) set.
Latency step_latency(double step_mg, std::uint64_t seed, double tol_mg, double pan_hz_error) {
  PanModelConfig pc;
  pc.seed = seed;
  pc.initial_load_mg = 1000.0;
  pc.natural_hz *= 1.0 + pan_hz_error;  // the estimator keeps its configured 2.5 Hz
  PanModel pan(pc);
  ScalePipeline pipeline;
  Calibration cal;
  cal.offset_counts = pc.offset_counts;
  cal.gain_mg_per_count = static_cast<float>(pc.gain_mg_per_count);
  pipeline.set_calibration(cal);
  std::uint64_t t = 0;
  for (int i = 0; i < 1500; ++i) pipeline.process(pan.sample_counts(t += 1000));
  const double target = 1000.0 + step_mg;
  pan.set_load_mg(target);
  Latency l;
  for (int ms = 0; ms < 4000; ++ms) {
    pipeline.process(pan.sample_counts(t += 1000));
    const ScaleReading r = pipeline.reading();
    const bool settled_ok =
        r.settled_valid && std::fabs(static_cast<double>(r.settled_mg) - target) <= tol_mg;
    const bool stable_ok =
        r.stable && std::fabs(static_cast<double>(r.filtered_mg) - target) <= tol_mg;
    if (!settled_ok)
      l.settled_ms = -1.0;
    else if (l.settled_ms < 0)
      l.settled_ms = ms;
    if (!stable_ok)
      l.stable_ms = -1.0;
    else if (l.stable_ms < 0)
      l.stable_ms = ms;
  }
  return l;
}

void settled_latency(benchmark::State& state, double pan_hz_error) {
  const double step_mg = static_cast<double>(state.range(0));
  std::vector<double> settled, stable;
  for (auto _ : state) {
    settled.clear();
    stable.clear();
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const Latency l = step_latency(step_mg, seed, 0.1, pan_hz_error);
      settled.push_back(l.settled_ms < 0 ? 4000.0 : l.settled_ms);
      stable.push_back(l.stable_ms < 0 ? 4000.0 : l.stable_ms);
    }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[(v.size() - 1) / 2] + v[v.size() / 2]);
  };
  const double s = median(settled), w = median(stable);
  state.counters["settled_ms"] = s;
  state.counters["wait_stable_ms"] = w;
  state.counters["ratio_x"] = w / s;
}

// Step sizes in mg; medians over 10 noise seeds. Pan 2.5 Hz, zeta 0.3, noise 0.03 mg.
void BM_SettledVsWaitUntilStable(benchmark::State& state) {
  settled_latency(state, 0.0);
}
BENCHMARK(BM_SettledVsWaitUntilStable)
    ->Arg(1)
    ->Arg(10)
    ->Arg(50)
    ->Arg(200)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
// Robustness: the real pan's natural frequency 5 % above what the estimator was given.
void BM_SettledVsWaitUntilStable_Pan5PctOff(benchmark::State& state) {
  settled_latency(state, 0.05);
}
BENCHMARK(BM_SettledVsWaitUntilStable_Pan5PctOff)
    ->Arg(10)
    ->Arg(50)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
