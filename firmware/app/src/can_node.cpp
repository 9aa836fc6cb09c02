#include "granular/firmware/can_node.hpp"

namespace granular::firmware {
namespace {
constexpr std::uint64_t kNever = 0xFFFFFFFFFFFFFFFFULL;
}

CanNode::CanNode(Application& application, CanTransmitter& can) : app_(application), can_(can) {}

void CanNode::start(std::uint64_t /*now_us*/) {}

void CanNode::send(const protocol::CanFrame& frame) {
  if (!can_.transmit(frame)) app_.count_can_tx_dropped();
}

void CanNode::on_frame(const protocol::CanFrame& /*frame*/, std::uint64_t /*now_us*/) {
  // The shared protocol's decoding is not merged yet: no id is known, so every frame is
  // counted as unknown and never acted on.
  app_.count_can_unknown();
}

void CanNode::poll(std::uint64_t now_us) {
  const bool bus_off = can_.bus_off();
  if (bus_off && !was_bus_off_) {
    app_.count_can_bus_off();
    bus_off_since_us_ = now_us;
    recovery_requested_ = false;
  }
  was_bus_off_ = bus_off;
  if (bus_off && !recovery_requested_ && now_us - bus_off_since_us_ >= kBusOffHoldOffUs) {
    can_.request_bus_off_recovery();
    recovery_requested_ = true;
  }
}

std::uint64_t CanNode::next_deadline_us() const {
  if (was_bus_off_ && !recovery_requested_) return bus_off_since_us_ + kBusOffHoldOffUs;
  return kNever;
}

}  // namespace granular::firmware
