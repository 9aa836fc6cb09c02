// Stop requests and the StopGuard that turns one into granular::Aborted at the next wait.
#include <gtest/gtest.h>

#include "granular/common/stop.hpp"

using namespace std::chrono_literals;

TEST(Stop, AGuardThrowsOnceAtTheNextWaitAfterARequest) {
  granular::clear_stop();
  granular::VirtualClock clock;
  int beats = 0;
  clock.schedule_periodic("heartbeat", 10ms, [&](granular::Nanoseconds) { ++beats; });
  granular::StopGuard guard(clock);
  clock.sleep_for(100ms);  // no request: nothing thrown
  EXPECT_FALSE(guard.fired());
  clock.schedule_periodic(
      "operator", 1s,
      [](granular::Nanoseconds) { granular::request_stop(granular::StopReason::sigterm); }, 50ms);
  try {
    clock.sleep_for(10s);
    FAIL() << "no Aborted";
  } catch (const granular::Aborted& e) {
    EXPECT_EQ(e.reason(), granular::StopReason::sigterm);
    EXPECT_NE(std::string(e.what()).find("SIGTERM"), std::string::npos);
  }
  ASSERT_TRUE(guard.fired_at().has_value());
  EXPECT_LE(*guard.fired_at(), 155ms);  // within one guard period of the request
  // Once: the cleanup after it waits on the same clock undisturbed, the heartbeat runs on.
  const int before = beats;
  EXPECT_NO_THROW(clock.sleep_for(100ms));
  EXPECT_GE(beats - before, 9);
  EXPECT_THROW(granular::throw_if_stop_requested(), granular::Aborted);
  granular::clear_stop();
  EXPECT_NO_THROW(granular::throw_if_stop_requested());
}

TEST(Stop, TheFirstReasonWins) {
  granular::clear_stop();
  granular::request_stop(granular::StopReason::control_socket);
  granular::request_stop(granular::StopReason::sigint);
  EXPECT_EQ(granular::stop_requested(), granular::StopReason::control_socket);
  granular::clear_stop();
  EXPECT_EQ(granular::stop_requested(), granular::StopReason::none);
}
