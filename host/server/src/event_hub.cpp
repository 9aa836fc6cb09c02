#include "granular/server/event_hub.hpp"

namespace granular::server {

std::uint64_t EventHub::publish(std::string type, std::string data) {
  std::uint64_t id = 0;
  {
    std::lock_guard lock(mutex_);
    id = next_id_++;
    events_.push_back(Event{id, std::move(type), std::move(data)});
    while (events_.size() > capacity_) events_.pop_front();
  }
  changed_.notify_all();
  return id;
}

std::vector<Event> EventHub::after(std::uint64_t after_id, std::chrono::milliseconds wait) {
  std::unique_lock lock(mutex_);
  auto has_new = [&] { return closed_ || (!events_.empty() && events_.back().id > after_id); };
  if (!has_new()) changed_.wait_for(lock, wait, has_new);
  std::vector<Event> out;
  if (closed_) return out;
  for (const Event& e : events_)
    if (e.id > after_id) out.push_back(e);
  return out;
}

void EventHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool EventHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::uint64_t EventHub::last_id() const {
  std::lock_guard lock(mutex_);
  return next_id_ - 1;
}

}  // namespace granular::server
