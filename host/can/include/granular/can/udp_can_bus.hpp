#pragma once
// A user-space CAN bus across processes on one machine (for the HIL rig where the kernel
// has no AF_CAN): every frame is one UDP datagram in the SocketCAN struct can_frame layout
// (wire_format.hpp).
//
// Bus membership: a bus is a block of `slots` consecutive UDP ports on 127.0.0.1 starting
// at port_base. Each member binds the first free port of the block; send() sends the
// datagram to every other port of the block (ports nobody holds simply drop it). So any
// number of processes up to `slots` join one bus by using the same port_base, in any order,
// and each sees every frame the others send, in the order each sender sent them. Loopback
// UDP does not lose datagrams unless a receive buffer overflows (the socket asks for 1 MiB).
#include <cstdint>
#include <string>

#include "granular/can/can_bus.hpp"

namespace granular::can {

class UdpCanBus final : public CanBus {
 public:
  static constexpr unsigned kDefaultSlots = 8;

  /// Joins the bus at `address`:`port_base`. Throws granular::CellFault naming the ports if
  /// every slot is taken or the socket cannot be created; std::invalid_argument if
  /// `address` is no IPv4 address, slots is 0 or port_base + slots exceeds 65536.
  UdpCanBus(const std::string& address, std::uint16_t port_base, unsigned slots = kDefaultSlots);
  ~UdpCanBus() override;

  bool send(const protocol::CanFrame& frame) override;
  [[nodiscard]] std::optional<protocol::CanFrame> receive() override;
  [[nodiscard]] BusStatus status() const override { return status_; }
  [[nodiscard]] std::string name() const override;
  /// The port this member bound.
  [[nodiscard]] std::uint16_t local_port() const { return local_port_; }

 private:
  int fd_ = -1;
  std::uint32_t address_be_ = 0;  ///< network byte order
  std::uint16_t port_base_;
  unsigned slots_;
  std::uint16_t local_port_ = 0;
  std::string address_text_;
  BusStatus status_;
};

}  // namespace granular::can
