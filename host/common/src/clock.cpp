#include "granular/common/clock.hpp"

#include <cassert>
#include <limits>
#include <stdexcept>
#include <thread>

namespace granular {

SteadyClock::SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}

Nanoseconds SteadyClock::now() const {
  return std::chrono::duration_cast<Nanoseconds>(std::chrono::steady_clock::now() - epoch_);
}

void SteadyClock::sleep_until(Nanoseconds t) {
  std::this_thread::sleep_until(epoch_ + t);
}

void SteadyClock::wait_for_activity(Nanoseconds deadline) {
  const Nanoseconds t = std::min(deadline, now() + poll_period_);
  sleep_until(t);
}

void VirtualClock::sleep_until(Nanoseconds t) {
  while (run_next_due(t)) {
  }
  if (t > now_) now_ = t;
}

void VirtualClock::wait_for_activity(Nanoseconds deadline) {
  if (!run_next_due(deadline) && deadline > now_) now_ = deadline;
}

bool VirtualClock::run_next_due(Nanoseconds limit) {
  std::size_t best = entries_.size();
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (!entries_[i].active) continue;
    if (best == entries_.size() || entries_[i].next < entries_[best].next) best = i;
  }
  if (best == entries_.size() || entries_[best].next > limit) return false;
  Entry& e = entries_[best];
  if (e.next > now_) now_ = e.next;
  e.next += e.period;
  // Copy: the activity may schedule new activities, which can reallocate entries_.
  Activity activity = e.activity;
  activity(now_);
  return true;
}

VirtualClock::ActivityId VirtualClock::schedule_periodic(std::string name, Nanoseconds period,
                                                         Activity activity, Nanoseconds phase) {
  if (period <= Nanoseconds{0}) throw std::invalid_argument("VirtualClock: period must be > 0");
  entries_.push_back(Entry{std::move(name), period, now_ + phase, std::move(activity), true});
  return entries_.size() - 1;
}

void VirtualClock::cancel(ActivityId id) {
  if (id < entries_.size()) entries_[id].active = false;
}

Nanoseconds VirtualClock::next_due() const {
  Nanoseconds best = Nanoseconds::max();
  for (const Entry& e : entries_)
    if (e.active && e.next < best) best = e.next;
  return best;
}

std::size_t VirtualClock::activity_count() const {
  std::size_t n = 0;
  for (const Entry& e : entries_) n += e.active ? 1U : 0U;
  return n;
}

}  // namespace granular
