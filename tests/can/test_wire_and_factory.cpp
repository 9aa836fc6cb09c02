#include <gtest/gtest.h>

#include "frames.hpp"
#include "granular/can/bus_factory.hpp"
#include "granular/can/socketcan_bus.hpp"
#include "granular/can/wire_format.hpp"
#include "granular/common/errors.hpp"

namespace granular::can {
namespace {

TEST(WireFormat, MatchesTheSocketCanStructLayout) {
  protocol::CanFrame f{};
  f.id = 0x123;
  f.length = 3;
  f.data[0] = 0xDE;
  f.data[1] = 0xAD;
  f.data[2] = 0xBE;
  f.data[5] = 0x55;  // beyond length: not sent
  const auto b = to_wire(f);
  const std::array<std::uint8_t, 16> expect{0x23, 0x01, 0,    0, 3, 0, 0, 0,
                                            0xDE, 0xAD, 0xBE, 0, 0, 0, 0, 0};
  EXPECT_EQ(b, expect);
  protocol::CanFrame back{};
  ASSERT_EQ(from_wire(b.data(), b.size(), back), WireResult::ok);
  EXPECT_TRUE(test::same(back, f));
}

TEST(WireFormat, RejectsWhatIsNotAClassicStandardDataFrame) {
  auto b = to_wire(test::numbered_frame(5));
  protocol::CanFrame out{};
  out.id = 0x42;
  EXPECT_EQ(from_wire(b.data(), 15, out), WireResult::wrong_size);
  EXPECT_EQ(from_wire(b.data(), 17, out), WireResult::wrong_size);
  for (int flag : {0x80, 0x40, 0x20}) {  // EFF, RTR, ERR in byte 3
    auto c = b;
    c[3] = static_cast<std::uint8_t>(flag);
    EXPECT_EQ(from_wire(c.data(), c.size(), out), WireResult::not_standard);
  }
  auto c = b;
  c[1] = 0x08;  // id 0x805
  EXPECT_EQ(from_wire(c.data(), c.size(), out), WireResult::not_standard);
  c = b;
  c[4] = 9;
  EXPECT_EQ(from_wire(c.data(), c.size(), out), WireResult::bad_length);
  EXPECT_EQ(out.id, 0x42) << "untouched on failure";
}

TEST(BusFactory, OpensInMemoryBusesByName) {
  auto a = open_bus("mem:factory");
  auto b = open_bus("mem:factory");
  auto other = open_bus("mem:other");
  ASSERT_TRUE(a->send(test::numbered_frame(3)));
  auto f = b->receive();
  ASSERT_TRUE(f);
  EXPECT_TRUE(test::same(*f, test::numbered_frame(3)));
  EXPECT_FALSE(other->receive());
  EXPECT_EQ(a->name(), "mem:factory");
}

TEST(BusFactory, OpensUdpBuses) {
  auto a = open_bus("udp:127.0.0.1:46100:3");
  EXPECT_EQ(a->name(), "udp:127.0.0.1:46100");
}

TEST(BusFactory, MalformedUrisAreUsageErrors) {
  for (const char* uri :
       {"", "vcan0", "mem:", "udp:127.0.0.1", "udp:127.0.0.1:notaport", "udp:127.0.0.1:70000",
        "udp:127.0.0.1:4000:x", "serial:/dev/tty", "socketcan:", "udp:nohost:4000"}) {
    EXPECT_THROW((void)open_bus(uri), UsageError) << uri;
  }
}

TEST(SocketCanBus, OpeningFailsClearlyWithoutKernelCan) {
  // These machines have no AF_CAN; where one has it, vcan-missing must fail clearly too.
  try {
    SocketCanBus bus("gnoif0");
    FAIL() << "opened a CAN interface that does not exist";
  } catch (const CellFault& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("socketcan:gnoif0"), std::string::npos) << what;
    EXPECT_TRUE(what.find("no CAN support") != std::string::npos ||
                what.find("no such CAN interface") != std::string::npos)
        << what;
  }
  EXPECT_THROW((void)open_bus("socketcan:vcan9"), CellFault);
  EXPECT_THROW(SocketCanBus(std::string(40, 'x')), std::invalid_argument);
}

}  // namespace
}  // namespace granular::can
