#pragma once
// The one clock interface of the host side, the simulated board, the rig and the world.
//
// Every component that needs time takes a Clock&. Real cells and the HIL rig run on
// SteadyClock (monotonic wall time). The in-process simulated cell runs on VirtualClock:
// time only moves when someone sleeps or waits, and simulated components (world, robot
// controller, board) are scheduled on it as periodic activities, so a whole dispense runs
// deterministically, single-threaded, in a fraction of its simulated duration.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace granular {

/// Time since the clock's epoch (its start), in nanoseconds.
using Nanoseconds = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  /// Time since the clock's epoch. Monotonic.
  [[nodiscard]] virtual Nanoseconds now() const = 0;
  /// Returns once now() >= t. Returns at once if t is already past.
  virtual void sleep_until(Nanoseconds t) = 0;
  /// For polling loops (waiting for a frame or a packet): returns after something may have
  /// happened (on a VirtualClock: the next scheduled activity ran) or at the deadline,
  /// whichever comes first. Never returns later than the deadline.
  virtual void wait_for_activity(Nanoseconds deadline) = 0;

  void sleep_for(Nanoseconds d) { sleep_until(now() + d); }
  [[nodiscard]] double now_s() const { return std::chrono::duration<double>(now()).count(); }
};

/// Monotonic wall-clock time (std::chrono::steady_clock) from construction.
class SteadyClock final : public Clock {
 public:
  SteadyClock();
  [[nodiscard]] Nanoseconds now() const override;
  void sleep_until(Nanoseconds t) override;
  /// Sleeps at most `poll_period` (default 100 us) or to the deadline.
  void wait_for_activity(Nanoseconds deadline) override;
  void set_poll_period(Nanoseconds p) { poll_period_ = p; }

 private:
  std::chrono::steady_clock::time_point epoch_;
  Nanoseconds poll_period_{std::chrono::microseconds(100)};
};

/// Discrete-event virtual time. Activities are periodic callbacks; sleeping runs every
/// activity that falls due, in time order (ties in registration order), then sets the time.
/// Not thread-safe: one simulation thread owns it.
class VirtualClock final : public Clock {
 public:
  using Activity = std::function<void(Nanoseconds now)>;
  using ActivityId = std::size_t;

  [[nodiscard]] Nanoseconds now() const override { return now_; }
  void sleep_until(Nanoseconds t) override;
  void wait_for_activity(Nanoseconds deadline) override;

  /// Runs `activity` every `period`, first at now() + `phase`. `name` is for diagnostics.
  /// Precondition: period > 0.
  ActivityId schedule_periodic(std::string name, Nanoseconds period, Activity activity,
                               Nanoseconds phase = Nanoseconds{0});
  /// Stops an activity. Safe to call from inside an activity.
  void cancel(ActivityId id);
  /// Time of the next due activity, or Nanoseconds::max() when none is scheduled.
  [[nodiscard]] Nanoseconds next_due() const;
  [[nodiscard]] std::size_t activity_count() const;

 private:
  struct Entry {
    std::string name;
    Nanoseconds period;
    Nanoseconds next;
    Activity activity;
    bool active;
  };
  bool run_next_due(Nanoseconds limit);
  Nanoseconds now_{0};
  std::vector<Entry> entries_;
};

}  // namespace granular
