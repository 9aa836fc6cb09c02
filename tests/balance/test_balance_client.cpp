// MtSicsClient against a scripted balance on a fake link, on virtual time: connect and
// identify, every weight answer, zero and tare, the faults (overload, underload, wrong unit,
// a silent line), a reconnect after a broken link, garbage on the line.
#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "granular/balance/client.hpp"

using namespace granular;
using namespace granular::balance;
using namespace std::chrono_literals;

namespace {

/// The scripted balance behind every link the connector opens.
struct Script {
  /// Answer (lines with CR LF, possibly garbage) to one command line.
  std::function<std::string(const std::string&)> answer;
  std::vector<std::string> commands;  ///< every command received, over all links
  int links_opened = 0;
  bool silent = false;   ///< swallow commands, answer nothing
  int break_reads = 0;   ///< the next N reads fail as a broken link
  int refuse_opens = 0;  ///< the next N opens fail
  std::string streamed;  ///< sent on every read while SIR runs
  bool sir = false;
};

class FakeLink final : public Transport {
 public:
  FakeLink(VirtualClock& clock, Script& script) : clock_(clock), script_(script) {}
  void write(const std::string& bytes) override {
    in_ += bytes;
    for (auto pos = in_.find("\r\n"); pos != std::string::npos; pos = in_.find("\r\n")) {
      const std::string cmd = in_.substr(0, pos);
      in_.erase(0, pos + 2);
      script_.commands.push_back(cmd);
      if (script_.silent) continue;
      script_.sir = cmd == "SIR";
      out_ += script_.answer(cmd);
    }
  }
  std::string read_some(int timeout_ms) override {
    if (script_.break_reads > 0) {
      --script_.break_reads;
      throw LinkError("fake: the balance closed the link");
    }
    if (script_.sir && !script_.silent && out_.empty()) out_ += script_.streamed;
    if (out_.empty()) {
      clock_.sleep_for(std::chrono::milliseconds(timeout_ms));
      return {};
    }
    // Deliver in small pieces, so lines arrive split across reads.
    const std::string piece = out_.substr(0, 7);
    out_.erase(0, piece.size());
    return piece;
  }
  [[nodiscard]] std::string describe() const override { return "fake"; }

 private:
  VirtualClock& clock_;
  Script& script_;
  std::string in_, out_;
};

std::string standard_answer(const std::string& cmd) {
  if (cmd == "@") return "I4 A \"SN0042\"\r\n";
  if (cmd == "I2") return "I2 A \"XPR226DR 220.0000 g\"\r\n";
  if (cmd == "I4") return "I4 A \"SN0042\"\r\n";
  if (cmd == "S") return "S S     12.3456 g\r\n";
  if (cmd == "SI") return "S D      0.1502 g\r\n";
  if (cmd == "SIR") return "";
  if (cmd == "Z") return "Z A\r\n";
  if (cmd == "T") return "T S     25.0000 g\r\n";
  if (cmd == "TAC") return "TAC A\r\n";
  return "ES\r\n";
}

struct Fixture : ::testing::Test {
  VirtualClock clock;
  Script script{standard_answer, {}, 0, false, 0, 0, {}, false};
  ClientSettings settings = [] {
    ClientSettings s;
    s.response_timeout_ms = 50;
    s.stable_timeout_ms = 200;
    s.reconnect_attempts = 2;
    s.reconnect_backoff_ms = 5;
    return s;
  }();
  MtSicsClient client{clock,
                      [this]() -> std::unique_ptr<Transport> {
                        if (script.refuse_opens > 0) {
                          --script.refuse_opens;
                          throw LinkError("fake: cannot connect");
                        }
                        ++script.links_opened;
                        return std::make_unique<FakeLink>(clock, script);
                      },
                      "fake", settings};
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

using BalanceClient = Fixture;

TEST_F(BalanceClient, ConnectResetsAndIdentifies) {
  client.connect();
  EXPECT_EQ(script.commands, (std::vector<std::string>{"@", "I2", "I4"}));
  EXPECT_EQ(client.identity().serial, "SN0042");
  EXPECT_EQ(client.identity().model, "XPR226DR");
  EXPECT_DOUBLE_EQ(client.identity().capacity_g, 220.0);
}

TEST_F(BalanceClient, StableImmediateAndStreamedWeightsInMilligrams) {
  client.connect();
  const Reading s = client.read_stable();
  EXPECT_NEAR(s.mass_mg, 12345.6, 1e-6);
  EXPECT_TRUE(s.stable);
  const Reading d = client.read_immediate();
  EXPECT_NEAR(d.mass_mg, 150.2, 1e-9);
  EXPECT_FALSE(d.stable);

  script.streamed = "S D   150.1 mg\r\nS I\r\nS S   150.2 mg\r\n";
  const Reading a = client.next_streamed();
  EXPECT_NEAR(a.mass_mg, 150.1, 1e-9);
  EXPECT_FALSE(a.stable);
  const Reading b = client.next_streamed();  // S I (busy) skipped
  EXPECT_NEAR(b.mass_mg, 150.2, 1e-9);
  EXPECT_TRUE(b.stable);
  client.stop_streaming();
  EXPECT_FALSE(client.streaming());
  EXPECT_EQ(script.commands.back(), "@");
}

TEST_F(BalanceClient, ZeroTareAndClearTare) {
  client.connect();
  client.zero();
  EXPECT_NEAR(client.tare(), 25000.0, 1e-6);
  client.clear_tare();
  EXPECT_EQ(script.commands, (std::vector<std::string>{"@", "I2", "I4", "Z", "T", "TAC"}));

  script.answer = [](const std::string& cmd) {
    if (cmd == "Z") return std::string("Z I\r\n");
    if (cmd == "T") return std::string("T +\r\n");
    if (cmd == "TAC") return std::string("ES\r\n");
    return standard_answer(cmd);
  };
  EXPECT_EQ(fault_of([&] { client.zero(); }), FaultKind::not_executable);
  EXPECT_EQ(fault_of([&] { client.tare(); }), FaultKind::out_of_range);
  EXPECT_EQ(fault_of([&] { client.clear_tare(); }), FaultKind::refused);
}

TEST_F(BalanceClient, OverloadUnderloadNoStabilityAndWrongUnitAreFaults) {
  client.connect();
  std::string weight;
  script.answer = [&](const std::string& cmd) {
    return cmd == "S" || cmd == "SI" ? weight : standard_answer(cmd);
  };
  weight = "S +\r\n";
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::overload);
  weight = "S -\r\n";
  EXPECT_EQ(fault_of([&] { client.read_immediate(); }), FaultKind::underload);
  weight = "S I\r\n";
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::not_executable);
  weight = "S S      0.0123 kg\r\n";
  try {
    client.read_stable();
    FAIL() << "a weight in kg was accepted";
  } catch (const BalanceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::wrong_unit);
    EXPECT_NE(std::string(e.what()).find("'kg'"), std::string::npos) << e.what();
  }
  weight = "ES\r\n";
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::refused);
}

TEST_F(BalanceClient, ASilentLineIsReconnectedThenAFault) {
  client.connect();
  script.silent = true;
  const auto start = clock.now();
  try {
    client.read_immediate();
    FAIL() << "a silent balance gave a reading";
  } catch (const BalanceFault& e) {
    EXPECT_TRUE(e.kind() == FaultKind::silent || e.kind() == FaultKind::link) << e.what();
    EXPECT_NE(std::string(e.what()).find("ms"), std::string::npos) << e.what();
  }
  // Initial link + one per reconnect attempt; bounded in time.
  EXPECT_EQ(script.links_opened, 1 + settings.reconnect_attempts);
  EXPECT_LT(clock.now() - start, 1s);

  // A stream that goes silent is a fault too, not a made-up reading.
  script.silent = false;
  client.connect();
  script.streamed = "S S   1.0 mg\r\n";
  EXPECT_NEAR(client.next_streamed().mass_mg, 1.0, 1e-12);
  script.silent = true;
  EXPECT_NE(fault_of([&] { client.next_streamed(); }), FaultKind::overload);
}

TEST_F(BalanceClient, ABrokenLinkIsReopenedAndTheCommandSentAgain) {
  client.connect();
  script.break_reads = 1;
  const Reading r = client.read_stable();
  EXPECT_NEAR(r.mass_mg, 12345.6, 1e-6);
  EXPECT_EQ(client.reconnects(), 1);
  EXPECT_EQ(script.links_opened, 2);

  // While streaming: the new link is reset and SIR sent again.
  script.streamed = "S D   2.5 mg\r\n";
  client.next_streamed();
  script.break_reads = 1;
  EXPECT_NEAR(client.next_streamed().mass_mg, 2.5, 1e-12);
  EXPECT_EQ(client.reconnects(), 2);
  EXPECT_EQ(script.commands.back(), "SIR");

  // A link that cannot be reopened: a link fault after the attempts.
  script.break_reads = 1;
  script.refuse_opens = 10;
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::link);
}

TEST_F(BalanceClient, AnotherBalanceAfterAReconnectIsRefused) {
  client.connect();
  script.break_reads = 1;
  script.answer = [](const std::string& cmd) {
    return cmd == "@" ? std::string("I4 A \"OTHER\"\r\n") : standard_answer(cmd);
  };
  EXPECT_EQ(fault_of([&] { client.read_stable(); }), FaultKind::identity);
}

TEST_F(BalanceClient, GarbageOnTheLineIsCountedAndSkipped) {
  script.answer = [](const std::string& cmd) {
    if (cmd == "S")
      return std::string("\x01\x02zz\r\nS S 12.x g\r\n") + std::string(400, '#') +
             "\r\nS S     12.3456 g\r\n";
    return standard_answer(cmd);
  };
  client.connect();
  const Reading r = client.read_stable();
  EXPECT_NEAR(r.mass_mg, 12345.6, 1e-6);
  EXPECT_EQ(client.garbled_lines(), 3u);

  // Only garbage: silence, never a reading.
  script.answer = [](const std::string& cmd) {
    return cmd == "SI" ? std::string("S D 1,5 g\r\n") : standard_answer(cmd);
  };
  EXPECT_EQ(fault_of([&] { client.read_immediate(); }), FaultKind::silent);
}

TEST_F(BalanceClient, AStaleStreamLineIsNotTakenForAnotherAnswer) {
  script.answer = [](const std::string& cmd) {
    if (cmd == "Z") return std::string("S D 0.5000 g\r\nZ A\r\n");
    return standard_answer(cmd);
  };
  client.connect();
  client.zero();
  EXPECT_EQ(client.unexpected_lines(), 1u);
}

TEST(BalanceEndpoint, TcpAndSerialEndpointsAreChecked) {
  const Endpoint e = parse_tcp_endpoint("127.0.0.1:4001");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 4001);
  EXPECT_THROW((void)parse_tcp_endpoint("localhost"), UsageError);
  EXPECT_THROW((void)parse_tcp_endpoint("h:0"), UsageError);
  EXPECT_THROW((void)parse_tcp_endpoint("h:70000"), UsageError);
  EXPECT_THROW((void)parse_tcp_endpoint("h:12x"), UsageError);
  EXPECT_EQ(serial_endpoint("/dev/ttyUSB0", 9600).baud, 9600);
  EXPECT_THROW((void)serial_endpoint("/dev/ttyUSB0", 9601), UsageError);
  EXPECT_THROW((void)serial_endpoint("", 9600), UsageError);
  EXPECT_THROW((void)open_serial("/nonexistent/tty", 9600), LinkError);
}
