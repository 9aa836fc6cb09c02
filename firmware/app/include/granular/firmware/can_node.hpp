#pragma once
// The CAN node: translates frames of the shared protocol into Application calls and sends
// what the application has to say (acknowledgements, heartbeat, telemetry, faults).
// Reactive like the application: on_frame() for each received frame, poll() from the main
// loop. Bus-off: the node sees the controller's bus-off flag in poll(), counts the entry,
// and asks for recovery after kBusOffHoldOffUs.
#include <cstdint>

#include "granular/firmware/application.hpp"
#include "granular/protocol/can_frame.hpp"

namespace granular::firmware {

class CanNode {
 public:
  static constexpr std::uint32_t kBusOffHoldOffUs = 10'000;

  /// Both must outlive the node.
  CanNode(Application& application, CanTransmitter& can);

  /// Boot: sends the boot report (reset cause, calibration status).
  void start(std::uint64_t now_us);
  /// One received frame. Frames for other nodes are ignored; unknown ids for this node and
  /// malformed frames are counted and never acted on.
  void on_frame(const protocol::CanFrame& frame, std::uint64_t now_us);
  /// Heartbeat, telemetry, fault reports, bus-off handling.
  void poll(std::uint64_t now_us);
  /// Earliest time poll() has something to send.
  [[nodiscard]] std::uint64_t next_deadline_us() const;

 private:
  void send(const protocol::CanFrame& frame);
  Application& app_;
  CanTransmitter& can_;
  bool was_bus_off_ = false;
  std::uint64_t bus_off_since_us_ = 0;
  bool recovery_requested_ = false;
};

}  // namespace granular::firmware
