#pragma once
// Same-process CAN bus: a hub with any number of endpoints. A frame sent on one endpoint
// is queued, in order, on every other endpoint (not on the sender). Deterministic and
// thread-safe (one mutex per hub); no time passes on it.
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "granular/can/can_bus.hpp"

namespace granular::can {

class InMemoryHub;

/// One endpoint of an InMemoryHub. Keeps its hub alive.
class InMemoryBus final : public CanBus {
 public:
  ~InMemoryBus() override;
  bool send(const protocol::CanFrame& frame) override;
  [[nodiscard]] std::optional<protocol::CanFrame> receive() override;
  [[nodiscard]] BusStatus status() const override;
  [[nodiscard]] std::string name() const override;
  /// Frames waiting to be received.
  [[nodiscard]] std::size_t pending() const;

 private:
  friend class InMemoryHub;
  InMemoryBus(std::shared_ptr<InMemoryHub> hub, std::size_t index);
  std::shared_ptr<InMemoryHub> hub_;
  std::size_t index_;
};

class InMemoryHub : public std::enable_shared_from_this<InMemoryHub> {
 public:
  /// Each endpoint queues at most `queue_capacity` frames; more are dropped and counted.
  /// Throws std::invalid_argument if queue_capacity is 0.
  static std::shared_ptr<InMemoryHub> create(std::string name, std::size_t queue_capacity = 4096);
  /// A new endpoint on this bus.
  std::unique_ptr<InMemoryBus> endpoint();
  /// Two endpoints on a fresh hub: the usual host <-> board link.
  static std::pair<std::unique_ptr<InMemoryBus>, std::unique_ptr<InMemoryBus>> pair(
      std::string name = "mem:pair");
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  friend class InMemoryBus;
  InMemoryHub(std::string name, std::size_t capacity)
      : name_(std::move(name)), capacity_(capacity) {}
  struct Endpoint {
    bool open = true;
    std::deque<protocol::CanFrame> queue;
    BusStatus status;
  };
  mutable std::mutex mutex_;
  std::string name_;
  std::size_t capacity_;
  std::vector<Endpoint> endpoints_;
};

}  // namespace granular::can
