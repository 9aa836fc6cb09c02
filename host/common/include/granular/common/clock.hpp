#pragma once
// The one clock interface of the host side, the simulated board, the rig and the world.
//
// Every component that needs time takes a Clock&. Real cells and the HIL rig run on
// SteadyClock (monotonic wall time). The in-process simulated cell runs on VirtualClock:
// time only moves when someone sleeps or waits, so a whole dispense runs deterministically,
// single-threaded, in a fraction of its simulated duration.
//
// Both clocks are also a cooperative scheduler: periodic activities (the host's heartbeat
// to the board, the simulated world, robot controller and board in the in-process cell)
// run inside sleep_until() and wait_for_activity() of the thread that owns the clock, in
// time order. An activity therefore runs only while its owner waits: a host that hangs
// stops its heartbeat, which is exactly what the board's failsafe must see.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace granular {

/// Time since the clock's epoch (its start), in nanoseconds.
using Nanoseconds = std::chrono::nanoseconds;

class Clock {
 public:
  using Activity = std::function<void(Nanoseconds now)>;
  using ActivityId = std::size_t;

  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  virtual ~Clock() = default;

  /// Time since the clock's epoch. Monotonic.
  [[nodiscard]] virtual Nanoseconds now() const = 0;
  /// Runs every activity that falls due up to t (in time order; ties in registration
  /// order), then returns with now() >= t. Returns at once if t is already past.
  void sleep_until(Nanoseconds t);
  /// For polling loops (waiting for a frame or a packet): runs the next due activity and
  /// returns, or returns at the deadline if none falls due before it. Never later than the
  /// deadline (a SteadyClock also returns after at most its poll period).
  void wait_for_activity(Nanoseconds deadline);

  void sleep_for(Nanoseconds d) { sleep_until(now() + d); }
  [[nodiscard]] double now_s() const { return std::chrono::duration<double>(now()).count(); }

  /// Runs `activity` every `period`, first at now() + `phase`. `name` is for diagnostics.
  /// Throws std::invalid_argument unless period > 0.
  ActivityId schedule_periodic(std::string name, Nanoseconds period, Activity activity,
                               Nanoseconds phase = Nanoseconds{0});
  /// Stops an activity. Safe to call from inside an activity, also for itself.
  void cancel(ActivityId id);
  /// Time of the next due activity, or Nanoseconds::max() when none is scheduled.
  [[nodiscard]] Nanoseconds next_due() const;
  [[nodiscard]] std::size_t activity_count() const;

  /// What the activities cost, for benchmarks that split a simulation's wall time between
  /// the simulated devices (the activities) and the code that waits on them.
  struct ActivityStats {
    std::string name;
    std::uint64_t runs = 0;  ///< times the activity ran
    Nanoseconds wall{0};     ///< wall time spent inside it (only while timing is on)
  };
  /// Measures the wall time of every activity run from now on (two steady-clock reads per
  /// run; off by default).
  void set_activity_timing(bool on) { timing_ = on; }
  /// One row per activity ever scheduled (cancelled ones included), in scheduling order.
  [[nodiscard]] std::vector<ActivityStats> activity_stats() const;

 protected:
  /// Moves time forward to t (virtual) or blocks until t (real). Called with t > now().
  virtual void advance_to(Nanoseconds t) = 0;
  /// Longest single wait of wait_for_activity() (real clocks poll; virtual clocks don't).
  [[nodiscard]] virtual Nanoseconds poll_period() const { return Nanoseconds::max(); }

 private:
  struct Entry {
    std::string name;
    Nanoseconds period;
    Nanoseconds next;
    Activity activity;
    bool active;
    std::uint64_t runs = 0;
    Nanoseconds wall{0};
  };
  /// Runs the earliest activity due at or before `limit`; false when there is none.
  bool run_next_due(Nanoseconds limit);
  std::vector<Entry> entries_;
  bool running_activity_ = false;
  bool timing_ = false;
};

/// Monotonic wall-clock time (std::chrono::steady_clock) from construction.
class SteadyClock final : public Clock {
 public:
  SteadyClock();
  [[nodiscard]] Nanoseconds now() const override;
  void set_poll_period(Nanoseconds p) { poll_period_ = p; }

 protected:
  void advance_to(Nanoseconds t) override;
  [[nodiscard]] Nanoseconds poll_period() const override { return poll_period_; }

 private:
  std::chrono::steady_clock::time_point epoch_;
  Nanoseconds poll_period_{std::chrono::microseconds(100)};
};

/// Discrete-event virtual time: only sleeping moves it. Not thread-safe: one simulation
/// thread owns it.
class VirtualClock final : public Clock {
 public:
  VirtualClock() = default;
  /// A paced virtual clock: time still moves only in sleeps and waits, but never faster than
  /// `max_rate` simulated seconds per real second since construction (0: as fast as the
  /// machine computes). For a simulated cell a person watches (the operator page).
  explicit VirtualClock(double max_rate);
  [[nodiscard]] Nanoseconds now() const override { return now_; }

 protected:
  void advance_to(Nanoseconds t) override;

 private:
  Nanoseconds now_{0};
  double max_rate_ = 0;
  std::chrono::steady_clock::time_point real_start_{};
};

}  // namespace granular
