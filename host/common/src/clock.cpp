#include "granular/common/clock.hpp"

#include <algorithm>
#include <stdexcept>
#include <thread>

namespace granular {

void Clock::sleep_until(Nanoseconds t) {
  while (run_next_due(t)) {
  }
  if (t > now()) advance_to(t);
}

void Clock::wait_for_activity(Nanoseconds deadline) {
  const Nanoseconds current = now();
  const Nanoseconds period = poll_period();
  Nanoseconds limit = deadline;
  if (period != Nanoseconds::max() && current + period < limit) limit = current + period;
  if (!run_next_due(limit) && limit > now()) advance_to(limit);
}

bool Clock::run_next_due(Nanoseconds limit) {
  // An activity that sleeps would re-enter here; it runs no other activity meanwhile.
  if (running_activity_) return false;
  std::size_t best = entries_.size();
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (!entries_[i].active) continue;
    if (best == entries_.size() || entries_[i].next < entries_[best].next) best = i;
  }
  if (best == entries_.size() || entries_[best].next > limit) return false;
  const Nanoseconds due = entries_[best].next;
  if (due > now()) advance_to(due);
  entries_[best].next += entries_[best].period;
  // Copy: the activity may schedule new activities, which can reallocate entries_.
  Activity activity = entries_[best].activity;
  running_activity_ = true;
  ++entries_[best].runs;
  const auto wall0 =
      timing_ ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
  try {
    activity(now());
  } catch (...) {
    running_activity_ = false;
    throw;
  }
  running_activity_ = false;
  if (timing_) entries_[best].wall += std::chrono::steady_clock::now() - wall0;
  return true;
}

Clock::ActivityId Clock::schedule_periodic(std::string name, Nanoseconds period, Activity activity,
                                           Nanoseconds phase) {
  if (period <= Nanoseconds{0}) throw std::invalid_argument("Clock: period must be > 0");
  entries_.push_back(
      Entry{std::move(name), period, now() + phase, std::move(activity), true, 0, Nanoseconds{0}});
  return entries_.size() - 1;
}

void Clock::cancel(ActivityId id) {
  if (id < entries_.size()) entries_[id].active = false;
}

Nanoseconds Clock::next_due() const {
  Nanoseconds best = Nanoseconds::max();
  for (const Entry& e : entries_)
    if (e.active && e.next < best) best = e.next;
  return best;
}

std::size_t Clock::activity_count() const {
  return static_cast<std::size_t>(
      std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.active; }));
}

std::vector<Clock::ActivityStats> Clock::activity_stats() const {
  std::vector<ActivityStats> out;
  out.reserve(entries_.size());
  for (const Entry& e : entries_) out.push_back(ActivityStats{e.name, e.runs, e.wall});
  return out;
}

SteadyClock::SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}

Nanoseconds SteadyClock::now() const {
  return std::chrono::duration_cast<Nanoseconds>(std::chrono::steady_clock::now() - epoch_);
}

void SteadyClock::advance_to(Nanoseconds t) {
  std::this_thread::sleep_until(epoch_ + t);
}

VirtualClock::VirtualClock(double max_rate)
    : max_rate_(max_rate), real_start_(std::chrono::steady_clock::now()) {
  if (!(max_rate >= 0)) throw std::invalid_argument("VirtualClock: max_rate must be >= 0");
}

void VirtualClock::advance_to(Nanoseconds t) {
  if (max_rate_ > 0) {
    const auto real_due =
        real_start_ +
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(std::chrono::duration<double>(t).count() / max_rate_));
    std::this_thread::sleep_until(real_due);
  }
  now_ = t;
}

}  // namespace granular
