// UdpCanBus: several members in one process, and two processes (fork) on one bus.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <vector>

#include "frames.hpp"
#include "granular/can/udp_can_bus.hpp"
#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"

namespace granular::can {
namespace {

using test::numbered_frame;
using test::same;
using namespace std::chrono_literals;

/// A port block unlikely to collide with a parallel test process.
std::uint16_t port_base(unsigned which) {
  return static_cast<std::uint16_t>(30000 + (static_cast<unsigned>(getpid()) % 1500) * 16 +
                                    which * 8 % 16);
}

std::optional<protocol::CanFrame> receive_within(CanBus& bus, Clock& clock, Nanoseconds timeout) {
  const Nanoseconds deadline = clock.now() + timeout;
  for (;;) {
    if (auto f = bus.receive()) return f;
    if (clock.now() >= deadline) return std::nullopt;
    clock.sleep_for(50us);
  }
}

TEST(UdpCanBus, MembersTakeFreeSlotsAndSeeEachOthersFrames) {
  SteadyClock clock;
  const std::uint16_t base = port_base(0);
  UdpCanBus a("127.0.0.1", base, 4);
  UdpCanBus b("127.0.0.1", base, 4);
  UdpCanBus c("127.0.0.1", base, 4);
  EXPECT_EQ(a.local_port(), base);
  EXPECT_EQ(b.local_port(), base + 1);
  EXPECT_EQ(c.local_port(), base + 2);
  ASSERT_TRUE(a.send(numbered_frame(10)));
  ASSERT_TRUE(b.send(numbered_frame(11)));
  auto at_b = receive_within(b, clock, 1s);
  ASSERT_TRUE(at_b);
  EXPECT_TRUE(same(*at_b, numbered_frame(10)));
  auto at_c1 = receive_within(c, clock, 1s);
  auto at_c2 = receive_within(c, clock, 1s);
  ASSERT_TRUE(at_c1 && at_c2);
  // Two different senders: order between them is not defined, each frame arrives once.
  EXPECT_TRUE((same(*at_c1, numbered_frame(10)) && same(*at_c2, numbered_frame(11))) ||
              (same(*at_c1, numbered_frame(11)) && same(*at_c2, numbered_frame(10))));
  auto at_a = receive_within(a, clock, 1s);
  ASSERT_TRUE(at_a);
  EXPECT_TRUE(same(*at_a, numbered_frame(11)));
  clock.sleep_for(5ms);
  EXPECT_FALSE(a.receive()) << "no echo of its own frame";
  EXPECT_FALSE(c.receive());
  UdpCanBus d("127.0.0.1", base, 4);
  EXPECT_THROW(UdpCanBus("127.0.0.1", base, 4), CellFault) << "all four slots taken";
}

TEST(UdpCanBus, ManyFramesArriveInOrderAndIntact) {
  SteadyClock clock;
  const std::uint16_t base = port_base(1);
  UdpCanBus sender("127.0.0.1", base, 2);
  UdpCanBus receiver("127.0.0.1", base, 2);
  constexpr unsigned kFrames = 20000;
  unsigned received = 0;
  for (unsigned n = 0; n < kFrames; ++n) {
    ASSERT_TRUE(sender.send(numbered_frame(n)));
    while (auto f = receiver.receive()) {  // drain as we go, like a real reader
      ASSERT_TRUE(same(*f, numbered_frame(received))) << received;
      ++received;
    }
  }
  while (received < kFrames) {
    auto f = receive_within(receiver, clock, 1s);
    ASSERT_TRUE(f) << "lost frame " << received;
    ASSERT_TRUE(same(*f, numbered_frame(received))) << received;
    ++received;
  }
  EXPECT_EQ(receiver.status().frames_received, kFrames);
  EXPECT_EQ(sender.status().frames_sent, kFrames);
}

TEST(UdpCanBus, TwoProcessesShareOneBus) {
  const std::uint16_t base = port_base(0) + 4;
  SteadyClock clock;
  UdpCanBus parent("127.0.0.1", base, 2);
  constexpr unsigned kFrames = 2000;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Child: join, echo every frame back with id + 1, stop at the frame with id 0x7FF.
    int code = 1;
    try {
      SteadyClock child_clock;
      UdpCanBus bus("127.0.0.1", base, 2);
      protocol::CanFrame hello{};
      hello.id = 0x123;
      bus.send(hello);
      const Nanoseconds deadline = child_clock.now() + 10s;
      while (child_clock.now() < deadline) {
        auto f = bus.receive();
        if (!f) {
          child_clock.sleep_for(20us);
          continue;
        }
        if (f->id == 0x7FF) {
          code = 0;
          break;
        }
        f->id = static_cast<std::uint16_t>((f->id + 1) % 0x7FF);
        bus.send(*f);
      }
    } catch (...) {
      code = 2;
    }
    _exit(code);
  }
  auto hello = receive_within(parent, clock, 5s);
  ASSERT_TRUE(hello) << "child never joined";
  EXPECT_EQ(hello->id, 0x123);
  unsigned echoed = 0;
  for (unsigned n = 0; n < kFrames; ++n) {
    protocol::CanFrame f = numbered_frame(n);
    f.id = static_cast<std::uint16_t>(n % 0x7FE);
    ASSERT_TRUE(parent.send(f));
    if (n % 64 == 63 || n + 1 == kFrames) {  // keep the window small
      while (echoed <= n) {
        auto back = receive_within(parent, clock, 2s);
        ASSERT_TRUE(back) << "no echo of frame " << echoed;
        protocol::CanFrame expect = numbered_frame(echoed);
        expect.id = static_cast<std::uint16_t>((echoed % 0x7FE + 1) % 0x7FF);
        ASSERT_TRUE(same(*back, expect)) << echoed;
        ++echoed;
      }
    }
  }
  protocol::CanFrame stop{};
  stop.id = 0x7FF;
  parent.send(stop);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(echoed, kFrames);
}

TEST(UdpCanBus, BadArgumentsAreRefusedClearly) {
  EXPECT_THROW(UdpCanBus("localhost-ish", 40000), std::invalid_argument);
  EXPECT_THROW(UdpCanBus("127.0.0.1", 65530, 8), std::invalid_argument);
  EXPECT_THROW(UdpCanBus("127.0.0.1", 40000, 0), std::invalid_argument);
}

}  // namespace
}  // namespace granular::can
