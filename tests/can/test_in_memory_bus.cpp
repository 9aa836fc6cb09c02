#include <gtest/gtest.h>

#include "frames.hpp"
#include "granular/can/in_memory_bus.hpp"

namespace granular::can {
namespace {

using test::numbered_frame;
using test::same;

TEST(InMemoryBus, PairCarriesFramesBothWaysInOrderIntact) {
  auto [host, board] = InMemoryHub::pair();
  for (unsigned n = 0; n < 5000; ++n) ASSERT_TRUE(host->send(numbered_frame(n)));
  EXPECT_EQ(board->pending(), 4096u) << "queue capacity bounds memory";
  for (unsigned n = 0; n < 4096; ++n) {
    auto f = board->receive();
    ASSERT_TRUE(f.has_value());
    ASSERT_TRUE(same(*f, numbered_frame(n))) << n;
  }
  EXPECT_FALSE(board->receive().has_value());
  EXPECT_EQ(board->status().frames_dropped, 5000u - 4096u);
  EXPECT_EQ(host->status().frames_sent, 5000u);
  EXPECT_FALSE(host->receive().has_value()) << "a bus does not receive its own frames";
  ASSERT_TRUE(board->send(numbered_frame(77)));
  auto back = host->receive();
  ASSERT_TRUE(back.has_value());
  EXPECT_TRUE(same(*back, numbered_frame(77)));
}

TEST(InMemoryBus, HubDeliversToEveryOtherEndpoint) {
  auto hub = InMemoryHub::create("mem:test", 16);
  auto a = hub->endpoint();
  auto b = hub->endpoint();
  auto c = hub->endpoint();
  ASSERT_TRUE(a->send(numbered_frame(1)));
  ASSERT_TRUE(c->send(numbered_frame(2)));
  EXPECT_TRUE(same(*b->receive(), numbered_frame(1)));
  EXPECT_TRUE(same(*b->receive(), numbered_frame(2)));
  EXPECT_TRUE(same(*a->receive(), numbered_frame(2)));
  EXPECT_TRUE(same(*c->receive(), numbered_frame(1)));
  EXPECT_FALSE(a->receive() || b->receive() || c->receive());
  c.reset();  // a closed endpoint no longer receives; the others go on
  ASSERT_TRUE(a->send(numbered_frame(3)));
  EXPECT_TRUE(same(*b->receive(), numbered_frame(3)));
}

TEST(InMemoryBus, RejectsFramesThatAreNotClassicCan) {
  auto [a, b] = InMemoryHub::pair();
  protocol::CanFrame f{};
  f.id = 0x800;
  EXPECT_FALSE(a->send(f));
  f.id = 0x7FF;
  f.length = 9;
  EXPECT_FALSE(a->send(f));
  EXPECT_EQ(a->status().send_failures, 2u);
  EXPECT_FALSE(a->status().last_error.empty());
  EXPECT_FALSE(b->receive().has_value());
  EXPECT_THROW((void)InMemoryHub::create("x", 0), std::invalid_argument);
}

}  // namespace
}  // namespace granular::can
