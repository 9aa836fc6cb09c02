// The rig's CAN fault options and fault model (label hil): the options of granular-rig-mcu
// and `granular rig up` parse, refuse bad values by name and round-trip through the
// launcher's arguments; FaultyCanBus delays both directions in order and a bus-off
// neither sends nor receives.
#include <gtest/gtest.h>

#include "common/cli_runner.hpp"
#include "granular/can/in_memory_bus.hpp"
#include "granular/common/errors.hpp"
#include "granular/rig/can_fault_plan.hpp"
#include "granular/rig/faulty_can_bus.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;

CanFaultPlan parse(const std::vector<std::string>& args) {
  CanFaultPlan plan;
  granular::testing::run_cli([&plan](CLI::App& app) { add_can_fault_options(app, plan); }, args);
  return plan;
}

TEST(CanFaultPlan, OptionsParseValidateAndRoundTripThroughTheLaunchersArguments) {
  const CanFaultPlan none = parse({});
  EXPECT_FALSE(none.any());
  EXPECT_NO_THROW(none.validate());
  EXPECT_TRUE(none.to_args().empty()) << "no faults: the MCU gets no fault options";

  const CanFaultPlan p =
      parse({"--can-drop", "0.02", "--can-truncate", "0.03", "--can-duplicate", "0.04",
             "--can-delay", "0.05", "--can-delay-ms", "40", "--can-bus-off-at-s", "20",
             "--can-bus-off-s", "1.5", "--can-fault-seed", "7"});
  EXPECT_TRUE(p.any());
  EXPECT_NO_THROW(p.validate());
  const CanFaultPlan again = parse(p.to_args());
  EXPECT_DOUBLE_EQ(again.drop, 0.02);
  EXPECT_DOUBLE_EQ(again.truncate, 0.03);
  EXPECT_DOUBLE_EQ(again.duplicate, 0.04);
  EXPECT_DOUBLE_EQ(again.delay, 0.05);
  EXPECT_DOUBLE_EQ(again.delay_ms, 40.0);
  ASSERT_TRUE(again.bus_off_at_s.has_value());
  EXPECT_DOUBLE_EQ(*again.bus_off_at_s, 20.0);
  EXPECT_DOUBLE_EQ(again.bus_off_s, 1.5);
  EXPECT_EQ(again.seed, 7u);
}

TEST(CanFaultPlan, BadValuesAreRefusedNamingTheOption) {
  auto message = [](const std::vector<std::string>& args) -> std::string {
    try {
      parse(args).validate();
    } catch (const UsageError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(message({"--can-drop", "1.5"}).find("--can-drop must be a probability"),
            std::string::npos);
  EXPECT_NE(message({"--can-truncate", "-0.1"}).find("--can-truncate"), std::string::npos);
  EXPECT_NE(message({"--can-delay", "0.1"}).find("--can-delay needs --can-delay-ms"),
            std::string::npos);
  EXPECT_NE(message({"--can-delay-ms", "10"}).find("--can-delay-ms needs --can-delay"),
            std::string::npos);
  EXPECT_NE(
      message({"--can-delay", "0.1", "--can-delay-ms", "20000"}).find("--can-delay-ms must be"),
      std::string::npos);
  EXPECT_NE(message({"--can-bus-off-at-s", "-1"}).find("--can-bus-off-at-s"), std::string::npos);
  EXPECT_NE(message({"--can-bus-off-at-s", "3", "--can-bus-off-s", "0"}).find("--can-bus-off-s"),
            std::string::npos);
  EXPECT_THROW(parse({"--can-drop", "abc"}), granular::testing::CliParseError);
}

struct Pair {
  std::shared_ptr<can::InMemoryHub> hub = can::InMemoryHub::create("mem:faults");
  std::unique_ptr<can::InMemoryBus> a = hub->endpoint(), b = hub->endpoint();
};

protocol::CanFrame frame(std::uint8_t n) {
  protocol::CanFrame f;
  f.id = 0x100;
  f.length = 1;
  f.data[0] = n;
  return f;
}

TEST(FaultyCanBus, DelaysBothDirectionsInOrderAndABusOffNeitherSendsNorReceives) {
  VirtualClock clock;
  Pair pair;
  FaultyCanBus faulty(*pair.a, clock, 1);
  faulty.faults.delay_min = faulty.faults.delay_max = 10ms;
  // Sent: held 10 ms, then released in order by pump() (or any send/receive).
  ASSERT_TRUE(faulty.send(frame(1)));
  ASSERT_TRUE(faulty.send(frame(2)));
  EXPECT_FALSE(pair.b->receive().has_value()) << "a delayed frame went out at once";
  clock.sleep_for(10ms);
  faulty.pump();
  auto f1 = pair.b->receive(), f2 = pair.b->receive();
  ASSERT_TRUE(f1 && f2);
  EXPECT_EQ(f1->data[0], 1);
  EXPECT_EQ(f2->data[0], 2);
  // Received: the same.
  pair.b->send(frame(3));
  EXPECT_FALSE(faulty.receive().has_value());
  clock.sleep_for(10ms);
  auto f3 = faulty.receive();
  ASSERT_TRUE(f3);
  EXPECT_EQ(f3->data[0], 3);
  EXPECT_EQ(faulty.delayed, 3u);

  faulty.faults = {};
  faulty.faults.bus_off = true;
  EXPECT_FALSE(faulty.send(frame(4)));
  pair.b->send(frame(5));
  EXPECT_FALSE(faulty.receive().has_value()) << "a bus-off controller receives nothing";
  EXPECT_EQ(faulty.status().state, can::BusState::bus_off);
  EXPECT_EQ(faulty.lost_bus_off, 2u);
  faulty.faults.bus_off = false;
  pair.b->send(frame(6));
  auto f6 = faulty.receive();
  ASSERT_TRUE(f6);
  EXPECT_EQ(f6->data[0], 6);
}

}  // namespace
}  // namespace granular::rig
