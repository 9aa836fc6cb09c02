#include "granular/can/in_memory_bus.hpp"

#include <stdexcept>

namespace granular::can {

const char* to_string(BusState s) {
  switch (s) {
    case BusState::active:
      return "active";
    case BusState::error_passive:
      return "error_passive";
    case BusState::bus_off:
      return "bus_off";
    case BusState::closed:
      return "closed";
  }
  return "unknown";
}

bool is_valid_frame(const protocol::CanFrame& frame) {
  return frame.id <= protocol::kMaxStandardId && frame.length <= protocol::kMaxDataLength;
}

std::shared_ptr<InMemoryHub> InMemoryHub::create(std::string name, std::size_t queue_capacity) {
  if (queue_capacity == 0) throw std::invalid_argument("InMemoryHub: queue capacity must be > 0");
  return std::shared_ptr<InMemoryHub>(new InMemoryHub(std::move(name), queue_capacity));
}

std::unique_ptr<InMemoryBus> InMemoryHub::endpoint() {
  std::lock_guard lock(mutex_);
  endpoints_.emplace_back();
  return std::unique_ptr<InMemoryBus>(new InMemoryBus(shared_from_this(), endpoints_.size() - 1));
}

std::pair<std::unique_ptr<InMemoryBus>, std::unique_ptr<InMemoryBus>> InMemoryHub::pair(
    std::string name) {
  auto hub = create(std::move(name));
  auto a = hub->endpoint();
  auto b = hub->endpoint();
  return {std::move(a), std::move(b)};
}

InMemoryBus::InMemoryBus(std::shared_ptr<InMemoryHub> hub, std::size_t index)
    : hub_(std::move(hub)), index_(index) {}

InMemoryBus::~InMemoryBus() {
  std::lock_guard lock(hub_->mutex_);
  auto& self = hub_->endpoints_[index_];
  self.open = false;
  self.queue.clear();
}

bool InMemoryBus::send(const protocol::CanFrame& frame) {
  std::lock_guard lock(hub_->mutex_);
  auto& self = hub_->endpoints_[index_];
  if (!is_valid_frame(frame)) {
    ++self.status.send_failures;
    self.status.last_error = "send: not a classic CAN 2.0A frame (id > 0x7FF or length > 8)";
    return false;
  }
  ++self.status.frames_sent;
  for (std::size_t i = 0; i < hub_->endpoints_.size(); ++i) {
    auto& other = hub_->endpoints_[i];
    if (i == index_ || !other.open) continue;
    if (other.queue.size() >= hub_->capacity_) {
      ++other.status.frames_dropped;
      other.status.last_error = "receive queue full: frame dropped";
      continue;
    }
    other.queue.push_back(frame);
  }
  return true;
}

std::optional<protocol::CanFrame> InMemoryBus::receive() {
  std::lock_guard lock(hub_->mutex_);
  auto& self = hub_->endpoints_[index_];
  if (self.queue.empty()) return std::nullopt;
  protocol::CanFrame f = self.queue.front();
  self.queue.pop_front();
  ++self.status.frames_received;
  return f;
}

BusStatus InMemoryBus::status() const {
  std::lock_guard lock(hub_->mutex_);
  return hub_->endpoints_[index_].status;
}

std::string InMemoryBus::name() const {
  return hub_->name();
}

std::size_t InMemoryBus::pending() const {
  std::lock_guard lock(hub_->mutex_);
  return hub_->endpoints_[index_].queue.size();
}

}  // namespace granular::can
