#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "granular/common/clock.hpp"

using namespace std::chrono_literals;
using granular::Nanoseconds;
using granular::VirtualClock;

TEST(VirtualClock, SleepRunsDueActivitiesInTimeOrder) {
  VirtualClock clock;
  std::vector<std::pair<char, Nanoseconds>> log;
  clock.schedule_periodic("a", 4ms, [&](Nanoseconds t) { log.emplace_back('a', t); });
  clock.schedule_periodic(
      "b", 1ms, [&](Nanoseconds t) { log.emplace_back('b', t); }, 1ms);
  clock.sleep_until(4ms);
  // a@0, b@1, b@2, b@3, then the tie at 4 ms in registration order: a@4, b@4.
  ASSERT_EQ(log.size(), 6U);
  EXPECT_EQ(log.front(), std::make_pair('a', Nanoseconds{0}));
  EXPECT_EQ(log[1], std::make_pair('b', Nanoseconds{1ms}));
  EXPECT_EQ(log[4], std::make_pair('a', Nanoseconds{4ms}));
  EXPECT_EQ(log[5], std::make_pair('b', Nanoseconds{4ms}));
  EXPECT_EQ(clock.now(), 4ms);
}

TEST(VirtualClock, WaitForActivityStopsAtNextActivityOrDeadline) {
  VirtualClock clock;
  int runs = 0;
  clock.schedule_periodic(
      "x", 10ms, [&](Nanoseconds) { ++runs; }, 10ms);
  clock.wait_for_activity(3ms);
  EXPECT_EQ(clock.now(), 3ms);
  EXPECT_EQ(runs, 0);
  clock.wait_for_activity(100ms);
  EXPECT_EQ(clock.now(), 10ms);
  EXPECT_EQ(runs, 1);
}

TEST(VirtualClock, CancelFromInsideActivity) {
  VirtualClock clock;
  int runs = 0;
  VirtualClock::ActivityId id = 0;
  id = clock.schedule_periodic("once", 1ms, [&](Nanoseconds) {
    ++runs;
    clock.cancel(id);
  });
  clock.sleep_until(10ms);
  EXPECT_EQ(runs, 1);
  EXPECT_EQ(clock.activity_count(), 0U);
}

TEST(VirtualClock, RejectsNonPositivePeriod) {
  VirtualClock clock;
  EXPECT_THROW(clock.schedule_periodic("bad", 0ms, [](Nanoseconds) {}), std::invalid_argument);
}

TEST(VirtualClock, PacedNeverRunsAheadOfItsRateAndStillRunsActivities) {
  VirtualClock clock(20.0);  // 20 simulated seconds a real second at most
  int runs = 0;
  clock.schedule_periodic("tick", std::chrono::milliseconds(100), [&](Nanoseconds) { ++runs; });
  const auto real_start = std::chrono::steady_clock::now();
  clock.sleep_for(std::chrono::seconds(2));  // 2 simulated seconds: at least 100 ms of real time
  const auto real = std::chrono::steady_clock::now() - real_start;
  EXPECT_GE(real, std::chrono::milliseconds(99));
  EXPECT_EQ(clock.now(), std::chrono::seconds(2));
  EXPECT_EQ(runs, 21);  // at 0, 100, ..., 2000 ms
  EXPECT_THROW(VirtualClock(-1.0), std::invalid_argument);
}

TEST(SteadyClock, IsMonotonicAndSleeps) {
  granular::SteadyClock clock;
  const Nanoseconds a = clock.now();
  clock.sleep_for(2ms);
  EXPECT_GE(clock.now() - a, 2ms);
}

TEST(SteadyClock, RunsActivitiesWhileSleeping) {
  granular::SteadyClock clock;
  int runs = 0;
  clock.schedule_periodic("tick", 1ms, [&](Nanoseconds) { ++runs; });
  clock.sleep_for(5ms);
  EXPECT_GE(runs, 5);
  EXPECT_LE(runs, 6);
}

TEST(VirtualClock, ActivityThatSleepsDoesNotReenter) {
  VirtualClock clock;
  int inner = 0;
  clock.schedule_periodic("sleeper", 10ms, [&](Nanoseconds) { clock.sleep_for(1ms); });
  clock.schedule_periodic(
      "other", 1ms, [&](Nanoseconds) { ++inner; }, 1ms);
  clock.sleep_until(20ms);
  EXPECT_EQ(inner, 20);
}

TEST(VirtualClock, CountsRunsAndTimesActivitiesOnlyWhenAsked) {
  VirtualClock clock;
  volatile double sink = 0;
  clock.schedule_periodic("fast", 1ms, [&](Nanoseconds) {});
  const auto busy = clock.schedule_periodic("busy", 5ms, [&](Nanoseconds) {
    for (int i = 0; i < 200000; ++i) sink = sink + 1.0;
  });
  clock.sleep_until(10ms);  // fast at 0..10 ms, busy at 0, 5, 10 ms
  auto stats = clock.activity_stats();
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats[0].name, "fast");
  EXPECT_EQ(stats[0].runs, 11u);
  EXPECT_EQ(stats[1].runs, 3u);
  EXPECT_EQ(stats[1].wall, Nanoseconds{0});  // timing is off by default
  clock.set_activity_timing(true);
  clock.sleep_until(20ms);
  clock.cancel(busy);
  clock.sleep_until(30ms);
  stats = clock.activity_stats();
  ASSERT_EQ(stats.size(), 2u);  // a cancelled activity keeps its row
  EXPECT_EQ(stats[0].runs, 31u);
  EXPECT_EQ(stats[1].runs, 5u);
  EXPECT_GT(stats[1].wall, Nanoseconds{0});
}
