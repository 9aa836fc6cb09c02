#pragma once
// The events the server streams to its clients (GET /api/v1/events, server-sent events):
// job state changes, phase changes, scale readings, robot joints. Thread-safe: the cell's
// thread publishes, each HTTP client's thread waits for what is new. Keeps the last
// `capacity` events, so a client that reconnects with Last-Event-ID misses nothing recent.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace granular::server {

struct Event {
  std::uint64_t id = 0;  ///< 1, 2, ... in publication order
  std::string type;      ///< "job", "phase", "scale", "joints"
  std::string data;      ///< a JSON object
};

class EventHub {
 public:
  explicit EventHub(std::size_t capacity = 4096) : capacity_(capacity) {}
  /// Appends an event and wakes the waiting clients. Returns its id.
  std::uint64_t publish(std::string type, std::string data);
  /// The events after `after_id` (oldest first), waiting up to `wait` for one if there is
  /// none yet. Empty after the wait, or once closed. (A bounded wait of an HTTP thread, so
  /// that a client that went away is noticed; no decision depends on its duration.)
  std::vector<Event> after(std::uint64_t after_id, std::chrono::milliseconds wait);
  /// Wakes every waiting client for good (server shutdown).
  void close();
  [[nodiscard]] bool closed() const;
  [[nodiscard]] std::uint64_t last_id() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Event> events_;
  std::size_t capacity_;
  std::uint64_t next_id_ = 1;
  bool closed_ = false;
};

}  // namespace granular::server
