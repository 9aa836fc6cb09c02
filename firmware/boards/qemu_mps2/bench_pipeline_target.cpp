// The scale pipeline's cost per ADC sample on the Cortex-M4F instruction set, measured
// under QEMU with -icount shift=0 (every instruction advances virtual time by 1 ns) with
// SysTick, calibrated against a loop of known instruction count. Prints instructions per
// sample; on the STM32G474 (0 wait states from cache, single-cycle FPU for most
// operations) cycles are of the same order. Run: cmake --build --preset firmware --target
// bench_pipeline_target_run
#include <cstdint>
#include <cstdio>

#include "granular/firmware/scale_pipeline.hpp"
#include "granular/firmware/sim/pan_model.hpp"

namespace {
volatile std::uint32_t& SYST_CSR = *reinterpret_cast<volatile std::uint32_t*>(0xE000E010U);
volatile std::uint32_t& SYST_RVR = *reinterpret_cast<volatile std::uint32_t*>(0xE000E014U);
volatile std::uint32_t& SYST_CVR = *reinterpret_cast<volatile std::uint32_t*>(0xE000E018U);

void systick_start() {
  SYST_RVR = 0xFFFFFFU;
  SYST_CVR = 0;
  SYST_CSR = 5U;  // enable, processor clock, no interrupt
}
std::uint32_t ticks_elapsed(std::uint32_t start) {
  return (start - SYST_CVR) & 0xFFFFFFU;
}

constexpr int kSamples = 4000;
std::int32_t samples[kSamples];
}  // namespace

int main() {
  granular::firmware::sim::PanModelConfig pc;
  granular::firmware::sim::PanModel pan(pc);
  for (int i = 0; i < kSamples; ++i) {
    if (i % 2000 == 500) pan.set_load_mg(pan.load_mg() + 40.0);
    samples[i] = pan.sample_counts(static_cast<std::uint64_t>(i + 1) * 1000U);
  }
  granular::firmware::ScalePipeline pipeline;
  systick_start();
  // Calibration: 200000 iterations of a 2-instruction loop.
  std::uint32_t start = SYST_CVR;
  std::uint32_t n = 200000;
  __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
  const std::uint32_t loop_ticks = ticks_elapsed(start);
  const double instructions_per_tick = 400000.0 / static_cast<double>(loop_ticks);
  start = SYST_CVR;
  for (int i = 0; i < kSamples; ++i) pipeline.process(samples[i]);
  const std::uint32_t pipeline_ticks = ticks_elapsed(start);
  const double per_sample = static_cast<double>(pipeline_ticks) * instructions_per_tick / kSamples;
  std::printf(
      "pipeline cost per ADC sample on Cortex-M4F (QEMU icount): %.0f instructions "
      "(%.2f %% of a 170 MHz core at 1 kHz if 1 instruction ~ 1 cycle)\n",
      per_sample, per_sample * 1000.0 / 170e6 * 100.0);
  return 0;
}
