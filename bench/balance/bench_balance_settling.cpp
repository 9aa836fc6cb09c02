// bench_balance_settling: how soon the host has a settled value of a laboratory balance, by
// the host's settled-value estimate on the balance's dynamic stream (SIR) against waiting
// for the balance's own stable flag, on the same stream of the same steps.
//
// A simulated MT-SICS balance (hil/balance_sim, on TCP) shows the world's scale pan
// (hil/world's ScaleModel: second-order pan, noise, drift), at 0.1 mg readability. Each trial
// steps the load by a random amount (as a pour or a shake adds material) and reads the
// stream until both methods have a value:
//   flag       the first `S S` (stable) reading after the balance has shown the step (`S D`)
//   estimate   the first valid estimate after the estimator has detected the step (restart)
// and compares each value with the true load (the pan's settled position plus its drift).
// Real time: about 2.5 s per trial. Prints JSON; --out DIR writes DIR/settling.json.
#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <vector>

#include "granular/balance/client.hpp"
#include "granular/balance/stream_settled_estimator.hpp"
#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/common/clock.hpp"
#include "granular/world/scale_model.hpp"

namespace {

using namespace granular;
using namespace std::chrono_literals;

struct MethodResult {
  bool found = false;
  double after_ms = 0, value_mg = 0, error_mg = 0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

nlohmann::json summary(const std::vector<MethodResult>& rs) {
  std::vector<double> t, e;
  for (const auto& r : rs)
    if (r.found) {
      t.push_back(r.after_ms);
      e.push_back(std::fabs(r.error_mg));
    }
  double within = 0;
  for (double x : e) within += x <= 0.1 ? 1 : 0;
  return {{"found", t.size()},
          {"median_time_ms", quantile(t, 0.5)},
          {"p90_time_ms", quantile(t, 0.9)},
          {"max_time_ms", quantile(t, 1.0)},
          {"median_abs_error_mg", quantile(e, 0.5)},
          {"p90_abs_error_mg", quantile(e, 0.9)},
          {"max_abs_error_mg", quantile(e, 1.0)},
          {"within_0_1_mg", e.empty() ? 0.0 : within / static_cast<double>(e.size())}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Settled value of an MT-SICS balance: the host's estimate on the dynamic "
      "stream against the balance's stable flag (real time, ~2.5 s per trial)"};
  int trials = 20;
  std::uint64_t seed = 1;
  double rate_hz = 20.0, min_step_mg = 2.0, max_step_mg = 80.0;
  balance_sim::SimulatedBalanceSettings bs;
  world::ScaleConfig pan;  // the world's pan: 0.8 Hz, zeta 0.8, 0.03 mg noise, drift
  std::string out_dir;
  app.add_option("--trials", trials, "Load steps")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the steps and the pan's noise")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "The balance's update rate (SIR)")
      ->check(CLI::Range(5.0, 100.0))
      ->capture_default_str();
  app.add_option("--min-step-mg", min_step_mg, "Smallest step")->capture_default_str();
  app.add_option("--max-step-mg", max_step_mg, "Largest step")->capture_default_str();
  app.add_option("--stable-band-mg", bs.stable_band_mg, "The balance's stability band")
      ->capture_default_str();
  app.add_option("--settle-ms", bs.settle_ms, "How long the balance wants the band held")
      ->capture_default_str();
  app.add_option("--out", out_dir, "Folder to write settling.json to");
  CLI11_PARSE(app, argc, argv);
  if (!(min_step_mg > 0) || max_step_mg < min_step_mg) {
    std::fprintf(stderr, "bench_balance_settling: need 0 < --min-step-mg <= --max-step-mg\n");
    return 2;
  }

  SteadyClock clock;
  std::mutex mutex;
  double load_mg = pan.container_mass_mg + 3000.0;
  world::ScaleModel model(pan, seed, load_mg);
  // The balance's thread weighs the pan now: its position plus drift and noise, as the
  // balance's cell (the world's ADC without its counts).
  bs.update_rate_hz = rate_hz;
  bs.load_mg = [&] {
    std::lock_guard lock(mutex);
    const std::int32_t c = model.sample_counts(clock.now());
    return (static_cast<double>(c) - pan.offset_counts) / pan.gain_counts_per_mg;
  };
  balance_sim::SimulatedBalance sim(bs);
  const int port = sim.listen_tcp(0);
  sim.start();
  balance::MtSicsClient client(clock,
                               balance::parse_tcp_endpoint("127.0.0.1:" + std::to_string(port)));
  client.connect();
  client.start_streaming();

  balance::StreamEstimatorSettings es;
  es.update_rate_hz = rate_hz;
  es.pan_natural_hz = pan.natural_frequency_hz;
  es.pan_damping = pan.damping_ratio;
  es.readability_mg = bs.readability_mg;
  balance::StreamSettledEstimator estimator(es);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(min_step_mg, max_step_mg);
  std::vector<MethodResult> flag(static_cast<std::size_t>(trials));
  std::vector<MethodResult> est(static_cast<std::size_t>(trials));
  nlohmann::json per_trial = nlohmann::json::array();
  // Rest first: the balance stable, the estimator valid.
  for (const auto until = clock.now() + 2s; clock.now() < until;)
    estimator.add(client.next_streamed().mass_mg);

  for (int i = 0; i < trials; ++i) {
    const double s_mg = step(rng);
    Nanoseconds t0;
    {
      std::lock_guard lock(mutex);
      model.advance_to(clock.now());
      load_mg += s_mg;
      model.set_load_mg(load_mg);
      t0 = clock.now();
    }
    const auto restarts0 = estimator.restarts();
    bool seen_dynamic = false;
    auto& f = flag[static_cast<std::size_t>(i)];
    auto& e = est[static_cast<std::size_t>(i)];
    double truth_mg = 0;
    const auto deadline = t0 + 10s;
    while ((!f.found || !e.found) && clock.now() < deadline) {
      const balance::Reading r = client.next_streamed();
      estimator.add(r.mass_mg);
      const double after_ms = std::chrono::duration<double, std::milli>(r.t - t0).count();
      {
        std::lock_guard lock(mutex);
        truth_mg = load_mg + model.drift_mg();
      }
      if (!r.stable) seen_dynamic = true;
      if (!f.found && seen_dynamic && r.stable)
        f = {true, after_ms, r.mass_mg, r.mass_mg - truth_mg};
      if (!e.found && estimator.restarts() > restarts0 && estimator.valid())
        e = {true, after_ms, estimator.estimate_mg(), estimator.estimate_mg() - truth_mg};
    }
    per_trial.push_back(
        {{"step_mg", s_mg},
         {"flag_ms", f.found ? nlohmann::json(f.after_ms) : nlohmann::json()},
         {"flag_error_mg", f.found ? nlohmann::json(f.error_mg) : nlohmann::json()},
         {"estimate_ms", e.found ? nlohmann::json(e.after_ms) : nlohmann::json()},
         {"estimate_error_mg", e.found ? nlohmann::json(e.error_mg) : nlohmann::json()}});
    std::fprintf(
        stderr,
        "trial %2d: step %5.1f mg  flag %6.0f ms (%+.3f mg)  estimate %6.0f ms (%+.3f mg)\n", i,
        s_mg, f.after_ms, f.error_mg, e.after_ms, e.error_mg);
    // Let the pan come to rest before the next step.
    for (const auto until = clock.now() + 500ms; clock.now() < until;)
      estimator.add(client.next_streamed().mass_mg);
  }
  client.stop_streaming();
  sim.stop();

  const nlohmann::json f_sum = summary(flag), e_sum = summary(est);
  nlohmann::json result = {{"inputs",
                            {{"trials", trials},
                             {"seed", seed},
                             {"rate_hz", rate_hz},
                             {"step_mg", {min_step_mg, max_step_mg}},
                             {"readability_mg", bs.readability_mg},
                             {"stable_band_mg", bs.stable_band_mg},
                             {"settle_ms", bs.settle_ms},
                             {"pan",
                              {{"natural_hz", pan.natural_frequency_hz},
                               {"damping", pan.damping_ratio},
                               {"noise_sd_mg", pan.noise_sd_mg},
                               {"drift_sd_mg", pan.drift_sd_mg}}},
                             {"estimator",
                              {{"restart_threshold_mg", es.restart_threshold_mg},
                               {"max_standard_error_mg", es.max_standard_error_mg},
                               {"min_fit_ms", es.min_fit_ms}}}}},
                           {"stable_flag", f_sum},
                           {"estimate", e_sum},
                           {"median_speedup_x", f_sum["median_time_ms"].get<double>() /
                                                    e_sum["median_time_ms"].get<double>()},
                           {"trials", per_trial}};
  const std::string text = result.dump(2);
  std::printf("%s\n", text.c_str());
  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    const auto path = std::filesystem::path(out_dir) / "settling.json";
    const auto tmp = path.string() + ".tmp";
    {
      std::ofstream o(tmp, std::ios::trunc);
      o << text << "\n";
      if (!o) {
        std::fprintf(stderr, "bench_balance_settling: cannot write %s\n", tmp.c_str());
        return 1;
      }
    }
    std::filesystem::rename(tmp, path);
  }
  return 0;
}
