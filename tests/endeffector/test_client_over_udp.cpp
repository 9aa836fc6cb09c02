// The client in real time against the fake board in another process, over the UDP bus.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fake_board.hpp"
#include "granular/can/udp_can_bus.hpp"
#include "granular/endeffector/end_effector_client.hpp"

namespace granular::endeffector {
namespace {

using namespace std::chrono_literals;

TEST(EndEffectorClientOverUdp, WorksAcrossProcessesInRealTime) {
  const auto base =
      static_cast<std::uint16_t>(38000 + (static_cast<unsigned>(getpid()) % 1000) * 4);
  SteadyClock clock;
  can::UdpCanBus host_bus("127.0.0.1", base, 2);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 0;
    try {
      SteadyClock board_clock;
      can::UdpCanBus board_bus("127.0.0.1", base, 2);
      test::FakeBoard board(board_clock, board_bus, 3);
      board.mass_mg = 777.125;
      board.stable = true;
      board_clock.sleep_for(20s);  // the parent ends us long before
    } catch (...) {
      code = 2;
    }
    _exit(code);
  }
  EndEffectorClient client(clock, host_bus, 3);
  // The child may still be joining the bus: retry connecting for a while.
  std::optional<BoardIdentity> id;
  for (int attempt = 0; attempt < 20 && !id; ++attempt) {
    try {
      id = client.connect();
    } catch (const std::exception&) {
      clock.sleep_for(100ms);
    }
  }
  ASSERT_TRUE(id) << "could not connect to the board process";
  EXPECT_EQ(id->board_serial, 321);
  EXPECT_TRUE(client.tare().ok());
  auto t = client.wait_for_stable(1s);
  ASSERT_TRUE(t);
  EXPECT_NEAR(t->mass_mg, 777.125, 1e-9);
  client.set_actuators_enabled(true);
  clock.sleep_for(50ms);
  EXPECT_TRUE(client.vibrate_continuous(0.4, 500ms).ok());
  EXPECT_TRUE(client.stop_vibration().ok());
  EXPECT_TRUE(client.board_alive());
  kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  clock.sleep_for(700ms);
  EXPECT_FALSE(client.board_alive()) << "the board process is gone";
}

}  // namespace
}  // namespace granular::endeffector
