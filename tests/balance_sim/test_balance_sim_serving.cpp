// The simulated MT-SICS balance (hil/balance_sim) and the host's client (host/balance)
// against it, over both transports: the pseudo-terminal as a serial port, and TCP.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "granular/balance/client.hpp"
#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/common/clock.hpp"

using namespace granular;
using namespace granular::balance;
using granular::balance_sim::SimulatedBalance;
using granular::balance_sim::SimulatedBalanceSettings;
using namespace std::chrono_literals;

namespace {

ClientSettings fast_client() {
  ClientSettings s;
  s.connect_timeout_ms = 500;
  s.response_timeout_ms = 200;
  s.stable_timeout_ms = 1000;
  s.reconnect_attempts = 2;
  s.reconnect_backoff_ms = 10;
  return s;
}

struct Sim : ::testing::Test {
  std::atomic<double> load_mg{2500.0};
  /// Alternates +/- this much around the load on every sample while > 0 (an unsettled pan).
  std::atomic<double> wobble_mg{0.0};
  std::atomic<int> sample{0};
  SimulatedBalanceSettings settings = [this] {
    SimulatedBalanceSettings s;
    s.load_mg = [this] {
      const double w = wobble_mg.load();
      return load_mg.load() + ((sample++ % 2) != 0 ? w : -w);
    };
    s.update_rate_hz = 100.0;
    s.settle_ms = 60;
    s.stable_band_mg = 0.2;
    s.stable_timeout_ms = 400;
    s.serial = "SIM42";
    s.model = "GRANULAR-SIM XS";
    s.capacity_g = 220.0;
    return s;
  }();
  std::unique_ptr<SimulatedBalance> balance;
  SteadyClock clock;

  void start(const SimulatedBalanceSettings& s) { balance = std::make_unique<SimulatedBalance>(s); }
  Endpoint tcp() {
    const int port = balance->listen_tcp(0);
    balance->start();
    return parse_tcp_endpoint("127.0.0.1:" + std::to_string(port));
  }
};

FaultKind fault_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const BalanceFault& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no BalanceFault";
  return FaultKind::refused;
}

}  // namespace

using BalanceSim = Sim;

TEST_F(BalanceSim, OverThePseudoTerminalAsASerialPort) {
  start(settings);
  const std::string path = balance->open_pty();
  balance->start();
  MtSicsClient client(clock, serial_endpoint(path, 9600), fast_client());
  client.connect();
  EXPECT_EQ(client.identity().serial, "SIM42");
  EXPECT_EQ(client.identity().model, "GRANULAR-SIM XS");
  EXPECT_DOUBLE_EQ(client.identity().capacity_g, 220.0);
  load_mg = 12345.67;
  const Reading r = client.read_stable();
  EXPECT_TRUE(r.stable);
  EXPECT_NEAR(r.mass_mg, 12345.7, 1e-6);  // 0.1 mg readability
  client.start_streaming();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(client.next_streamed().mass_mg, 12345.7, 1e-6);
  client.stop_streaming();
}

TEST_F(BalanceSim, OverTcpStreamingShowsDynamicThenStable) {
  start(settings);
  MtSicsClient client(clock, tcp(), fast_client());
  client.connect();
  EXPECT_EQ(client.identity().serial, "SIM42");
  (void)client.read_stable();
  client.start_streaming();
  load_mg = 2650.0;  // material lands on the pan
  bool saw_dynamic = false, saw_stable_after = false;
  Nanoseconds last{0};
  for (int i = 0; i < 60 && !saw_stable_after; ++i) {
    const Reading r = client.next_streamed();
    EXPECT_GE(r.t, last);
    last = r.t;
    if (!r.stable && std::abs(r.mass_mg - 2650.0) < 1e-6) saw_dynamic = true;
    if (r.stable && saw_dynamic) {
      EXPECT_NEAR(r.mass_mg, 2650.0, 1e-6);
      saw_stable_after = true;
    }
  }
  EXPECT_TRUE(saw_dynamic);
  EXPECT_TRUE(saw_stable_after);
  client.stop_streaming();
}

TEST_F(BalanceSim, ZeroTareAndClearTare) {
  start(settings);
  MtSicsClient client(clock, tcp(), fast_client());
  client.connect();
  client.zero();
  EXPECT_NEAR(client.read_stable().mass_mg, 0.0, 1e-9);
  load_mg = 2700.0;
  EXPECT_NEAR(client.read_stable().mass_mg, 200.0, 1e-6);
  EXPECT_NEAR(client.tare(), 200.0, 1e-6);
  EXPECT_NEAR(client.read_stable().mass_mg, 0.0, 1e-9);
  load_mg = 2760.4;
  EXPECT_NEAR(client.read_immediate().mass_mg, 60.4, 1e-6);
  client.clear_tare();
  EXPECT_NEAR(client.read_stable().mass_mg, 260.4, 1e-6);
}

TEST_F(BalanceSim, NoStabilityOverloadUnderloadAndUnknownCommands) {
  start(settings);
  const Endpoint e = tcp();
  MtSicsClient client(clock, e, fast_client());
  client.connect();
  wobble_mg = 1.0;
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::not_executable);  // S I
  EXPECT_EQ(fault_of([&] { client.zero(); }), FaultKind::not_executable);         // Z I
  EXPECT_FALSE(client.read_immediate().stable);                                   // S D
  wobble_mg = 0.0;
  load_mg = 230e3;
  EXPECT_EQ(fault_of([&] { client.read_immediate(); }), FaultKind::overload);
  load_mg = -5000.0;
  EXPECT_EQ(fault_of([&] { client.read_immediate(); }), FaultKind::underload);

  auto raw = open_tcp(e.host, e.port, 500);
  raw->write("XYZ\r\nSR\r\n");
  LineSplitter lines;
  std::string got;
  const auto deadline = clock.now() + 1s;
  int n = 0;
  while (n < 2 && clock.now() < deadline) {
    lines.feed(raw->read_some(50));
    while (auto l = lines.next_line()) {
      got += *l + "|";
      ++n;
    }
  }
  EXPECT_EQ(got, "ES|ES|");
}

TEST_F(BalanceSim, MilligramsAndAWrongHostUnit) {
  settings.unit = "mg";
  start(settings);
  {
    MtSicsClient client(clock, tcp(), fast_client());
    client.connect();
    load_mg = 150.26;
    EXPECT_NEAR(client.read_stable().mass_mg, 150.3, 1e-9);
  }
  balance.reset();
  settings.unit = "ct";  // carats
  start(settings);
  MtSicsClient client(clock, tcp(), fast_client());
  client.connect();
  EXPECT_EQ(fault_of([&] { client.read_immediate(); }), FaultKind::wrong_unit);
}

TEST_F(BalanceSim, ADroppedConnectionIsReconnectedAndTheStreamResumes) {
  start(settings);
  MtSicsClient client(clock, tcp(), fast_client());
  client.connect();
  client.start_streaming();
  (void)client.next_streamed();
  balance->drop_connections();
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(client.next_streamed().mass_mg, 2500.0, 1e-6);
  EXPECT_EQ(client.reconnects(), 1);
  EXPECT_EQ(client.garbled_lines(), 0u);
}

TEST_F(BalanceSim, ASilentBalanceIsAFaultWithinItsTimeouts) {
  start(settings);
  MtSicsClient client(clock, tcp(), fast_client());
  client.connect();
  client.start_streaming();
  (void)client.next_streamed();
  balance->set_silent(true);
  const auto start_t = clock.now();
  const FaultKind kind = fault_of([&] { (void)client.next_streamed(); });
  EXPECT_TRUE(kind == FaultKind::silent || kind == FaultKind::link);
  // 3 silent windows of 200 ms and 2 backoffs, with some slack for a loaded machine.
  EXPECT_LT(clock.now() - start_t, 3s);
}
