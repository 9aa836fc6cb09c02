#pragma once
// Opens a CAN bus from a URI-like string (cell files, CLI options):
//   mem:NAME                  in-memory hub NAME of this process (created on first use;
//                             every open of the same NAME is a new endpoint on it)
//   udp:ADDRESS:PORT_BASE     UdpCanBus (e.g. udp:127.0.0.1:47000), 8 slots
//   udp:ADDRESS:PORT_BASE:SLOTS
//   socketcan:IFACE           SocketCanBus (e.g. socketcan:vcan0)
#include <memory>
#include <string>

#include "granular/can/can_bus.hpp"

namespace granular::can {

/// Opens the bus. Throws granular::UsageError naming the problem for a malformed URI, and
/// granular::CellFault if the transport cannot be opened (e.g. no AF_CAN, ports taken).
[[nodiscard]] std::unique_ptr<CanBus> open_bus(const std::string& uri);

}  // namespace granular::can
