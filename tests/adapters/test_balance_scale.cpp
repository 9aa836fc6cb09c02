// BalanceScale: the supervisor's ScalePort over an MT-SICS balance (the simulated one of
// hil/balance_sim, on TCP), with the vibration motor left to another ScalePort (the board's).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "granular/adapters/balance_scale.hpp"
#include "granular/balance/client.hpp"
#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/common/clock.hpp"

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
