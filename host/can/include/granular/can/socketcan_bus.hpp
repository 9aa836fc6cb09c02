#pragma once
// Linux kernel CAN: a raw CAN_RAW socket bound to one interface (can0, vcan0). Classic
// standard-id data frames only: extended and remote frames received are dropped (counted).
// Error frames are enabled (CAN_RAW_ERR_FILTER) and turn into the bus state and counters:
// bus-off, error-passive / warning, restarted, and protocol / ACK / transmit-timeout errors.
#include <string>

#include "granular/can/can_bus.hpp"

namespace granular::can {

class SocketCanBus final : public CanBus {
 public:
  /// Opens `interface` (e.g. "vcan0"). Throws granular::CellFault with the reason if the
  /// kernel has no CAN (AF_CAN unsupported: then use a udp: bus), the interface does not
  /// exist, or binding fails; std::invalid_argument for an empty or too long name.
  explicit SocketCanBus(const std::string& interface);
  ~SocketCanBus() override;

  /// False (counted) if the frame is invalid, the bus is bus-off, or the kernel's transmit
  /// queue is full (ENOBUFS / EAGAIN).
  bool send(const protocol::CanFrame& frame) override;
  /// Reads until a data frame arrives or nothing is waiting; error frames update status().
  [[nodiscard]] std::optional<protocol::CanFrame> receive() override;
  [[nodiscard]] BusStatus status() const override { return status_; }
  [[nodiscard]] std::string name() const override { return "socketcan:" + interface_; }

 private:
  int fd_ = -1;
  std::string interface_;
  BusStatus status_;
};

}  // namespace granular::can
