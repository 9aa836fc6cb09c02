// BalanceScale: the supervisor's ScalePort over an MT-SICS balance (the simulated one of
// hil/balance_sim, on TCP), with the vibration motor left to another ScalePort (the board's):
// settled masses from the stream estimate or the balance's stable flag.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "granular/adapters/balance_scale.hpp"
#include "granular/balance/client.hpp"
#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/common/clock.hpp"
#include "granular/world/scale_model.hpp"

using namespace granular;
using namespace std::chrono_literals;

namespace {

/// The board's side: only the motor is used.
struct MotorOnly final : supervisor::ScalePort {
  int starts = 0, stops = 0, weighs = 0;
  double last_duty = 0;
  double settled_mass_mg() override {
    ++weighs;
    return -1.0;
  }
  void tare() override { ++weighs; }
  void start_vibration(double duty_0_1, Nanoseconds) override {
    ++starts;
    last_duty = duty_0_1;
  }
  void stop_vibration() override { ++stops; }
};

struct Fixture : ::testing::Test {
  std::atomic<double> load_mg{3000.0};
  std::atomic<double> wobble_mg{0.0};
  std::atomic<int> n{0};
  std::unique_ptr<balance_sim::SimulatedBalance> sim;
  SteadyClock clock;
  std::unique_ptr<balance::MtSicsClient> client;
  MotorOnly board;

  void SetUp() override {
    balance_sim::SimulatedBalanceSettings s;
    s.load_mg = [this] { return load_mg.load() + ((n++ % 2) != 0 ? wobble_mg.load() : 0.0); };
    s.update_rate_hz = 100.0;
    s.settle_ms = 50;
    s.stable_timeout_ms = 100;  // S I after 100 ms without stability
    sim = std::make_unique<balance_sim::SimulatedBalance>(s);
    const int port = sim->listen_tcp(0);
    sim->start();
    balance::ClientSettings c;
    c.response_timeout_ms = 300;
    c.stable_timeout_ms = 500;
    client = std::make_unique<balance::MtSicsClient>(
        clock, balance::parse_tcp_endpoint("127.0.0.1:" + std::to_string(port)), c);
    client->connect();
  }
};

}  // namespace

using BalanceScale = Fixture;

TEST_F(BalanceScale, WeighsAndTaresOnTheBalanceAndVibratesOnTheBoard) {
  adapters::BalanceScale scale(clock, *client, board);
  scale.tare();
  EXPECT_NEAR(scale.settled_mass_mg(), 0.0, 1e-9);
  load_mg = 3060.04;
  EXPECT_NEAR(scale.settled_mass_mg(), 60.0, 1e-6);
  scale.start_vibration(0.4, 200ms);
  scale.stop_vibration();
  EXPECT_EQ(board.starts, 1);
  EXPECT_DOUBLE_EQ(board.last_duty, 0.4);
  EXPECT_EQ(board.stops, 1);
  EXPECT_EQ(board.weighs, 0) << "the board's load cell is not used";
}

TEST_F(BalanceScale, AsksAgainUntilStableThenFailsAtItsTimeout) {
  adapters::BalanceScaleSettings settings;
  settings.settle_timeout = 600ms;
  settings.retry_pause = 20ms;
  adapters::BalanceScale scale(clock, *client, board, settings);
  wobble_mg = 2.0;  // never stable: the balance answers S I, again and again
  const auto t0 = clock.now();
  try {
    (void)scale.settled_mass_mg();
    FAIL() << "an unsettled balance gave a settled mass";
  } catch (const balance::BalanceFault& e) {
    EXPECT_EQ(e.kind(), balance::FaultKind::not_executable);
    EXPECT_NE(std::string(e.what()).find("did not settle within"), std::string::npos) << e.what();
  }
  EXPECT_GE(clock.now() - t0, 500ms);
  EXPECT_LT(clock.now() - t0, 3s);

  // An overload is not waited out.
  wobble_mg = 0.0;
  load_mg = 300e3;
  try {
    (void)scale.settled_mass_mg();
    FAIL() << "an overload gave a mass";
  } catch (const balance::BalanceFault& e) {
    EXPECT_EQ(e.kind(), balance::FaultKind::overload);
  }
}

namespace {

/// A balance that shows the world's pan (hil/world ScaleModel: 0.8 Hz, damping 0.8, noise,
/// drift) at 20 readings per second, as the rig's balance does: a load step rings down over
/// a couple of seconds before the balance calls it stable.
struct PanFixture : ::testing::Test {
  std::mutex mutex;
  world::ScaleConfig pan;
  double load_mg = pan.container_mass_mg + 3000.0;
  world::ScaleModel model{pan, 7, load_mg};
  SteadyClock clock;
  std::unique_ptr<balance_sim::SimulatedBalance> sim;
  std::unique_ptr<balance::MtSicsClient> client;
  MotorOnly board;
  double tare_truth_mg = 0;

  void SetUp() override {
    balance_sim::SimulatedBalanceSettings s;
    s.update_rate_hz = 20.0;
    s.load_mg = [this] {
      std::lock_guard lock(mutex);
      const std::int32_t c = model.sample_counts(clock.now());
      return (static_cast<double>(c) - pan.offset_counts) / pan.gain_counts_per_mg;
    };
    sim = std::make_unique<balance_sim::SimulatedBalance>(s);
    const int port = sim->listen_tcp(0);
    sim->start();
    client = std::make_unique<balance::MtSicsClient>(
        clock, balance::parse_tcp_endpoint("127.0.0.1:" + std::to_string(port)));
    client->connect();
  }
  /// What the pan truly holds now (load and drift), mg.
  double truth_mg() {
    std::lock_guard lock(mutex);
    model.advance_to(clock.now());
    return load_mg + model.drift_mg();
  }
  void step(double mass_mg) {
    std::lock_guard lock(mutex);
    model.advance_to(clock.now());
    load_mg += mass_mg;
    model.set_load_mg(load_mg);
  }
  /// Tares at rest and remembers the truth the net weights are measured from.
  void tare(adapters::BalanceScale& scale) {
    scale.tare();
    tare_truth_mg = truth_mg();
  }
  /// Steps the load by `mass_mg`, weighs it at once; returns {net mass, seconds taken}.
  std::pair<double, double> weigh_step(adapters::BalanceScale& scale, double mass_mg) {
    step(mass_mg);
    const auto t0 = clock.now();
    const double m = scale.settled_mass_mg();
    return {m, std::chrono::duration<double>(clock.now() - t0).count()};
  }
};

adapters::BalanceScaleSettings with(adapters::SettleSource source) {
  adapters::BalanceScaleSettings s;
  s.settle = source;
  return s;
}

}  // namespace

using BalanceScaleOnAPan = PanFixture;

TEST_F(BalanceScaleOnAPan, TheStreamEstimateWeighsAStepAsWellAsTheStableFlag) {
  adapters::BalanceScale estimate(clock, *client, board, with(adapters::SettleSource::estimate));
  adapters::BalanceScale flag(clock, *client, board, with(adapters::SettleSource::stable_flag));
  tare(estimate);

  const auto [m_est, s_est] = weigh_step(estimate, 47.3);
  const double truth_est = truth_mg() - tare_truth_mg;
  EXPECT_EQ(estimate.last_source(), adapters::SettleSource::estimate);
  EXPECT_NEAR(m_est, truth_est, 0.3) << "the stream estimate of a 47.3 mg step";

  const auto [m_flag, s_flag] = weigh_step(flag, 61.8);
  const double truth_flag = truth_mg() - tare_truth_mg;
  EXPECT_EQ(flag.last_source(), adapters::SettleSource::stable_flag);
  EXPECT_EQ(flag.estimates(), 0U) << "stable-flag never uses the stream";
  EXPECT_NEAR(m_flag, truth_flag, 0.3) << "the stable weight of a 61.8 mg step";
  std::printf(
      "settled after a step: stream estimate %.2f s (%+.3f mg), stable flag %.2f s "
      "(%+.3f mg)\n",
      s_est, m_est - truth_est, s_flag, m_flag - truth_flag);
  EXPECT_FALSE(client->streaming()) << "the stream is stopped after each weighing";
}

TEST_F(BalanceScaleOnAPan, AnEstimateThatDoesNotConvergeFallsBackToTheStableWeight) {
  adapters::BalanceScaleSettings s = with(adapters::SettleSource::estimate);
  s.estimator.max_standard_error_mg = 1e-9;  // never met: the fit never counts as settled
  s.estimate_timeout = 1s;
  adapters::BalanceScale scale(clock, *client, board, s);
  tare(scale);
  const auto [m, seconds] = weigh_step(scale, 35.0);
  EXPECT_EQ(scale.last_source(), adapters::SettleSource::stable_flag);
  EXPECT_EQ(scale.estimates(), 0U);
  EXPECT_EQ(scale.stable_reads(), 1U);
  EXPECT_NEAR(m, truth_mg() - tare_truth_mg, 0.3) << "the fallback is the balance's own weight";
  EXPECT_FALSE(client->streaming());
  (void)seconds;
}
