#pragma once
// The one CAN bus interface of the host side, the rig and the tests. Transports:
//   InMemoryBus (in_memory_bus.hpp)   same process, deterministic
//   UdpCanBus (udp_can_bus.hpp)       across processes, one UDP datagram per frame on loopback
//   SocketCanBus (socketcan_bus.hpp)  Linux kernel CAN (can0, vcan0)
// and open_bus() (bus_factory.hpp) from a URI: mem:NAME, udp:127.0.0.1:PORT_BASE,
// socketcan:IFACE.
//
// Every transport carries classic CAN 2.0A data frames only (11-bit id, <= 8 bytes): the
// frames the protocol codec produces. A bus does not receive the frames it sent itself.
#include <cstdint>
#include <optional>
#include <string>

#include "granular/protocol/can_frame.hpp"

namespace granular::can {

/// Error state of the bus as the transport sees it (ISO 11898 fault confinement for
/// SocketCAN; the software transports are always active while open).
enum class BusState : std::uint8_t {
  active,         ///< normal operation
  error_passive,  ///< controller reported error-passive (or error-warning) state
  bus_off,        ///< controller is bus-off: nothing is sent until it restarts
  closed,         ///< the transport failed or was closed; send() returns false
};

[[nodiscard]] const char* to_string(BusState s);

struct BusStatus {
  BusState state = BusState::active;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t send_failures = 0;   ///< send() returned false
  std::uint64_t frames_dropped = 0;  ///< received but lost (queue full) or malformed
  std::uint64_t error_frames = 0;    ///< SocketCAN error frames seen
  std::string last_error;            ///< human-readable, empty if none
};

class CanBus {
 public:
  CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;
  virtual ~CanBus() = default;

  /// Queues `frame` for transmission. Returns false (and counts a send failure) if the
  /// frame is invalid (id > 0x7FF or length > 8), the bus is bus-off or closed, or the
  /// transmit queue is full. Never blocks.
  virtual bool send(const protocol::CanFrame& frame) = 0;
  /// The next received frame, or nullopt if none is waiting. Never blocks. Frames from one
  /// sender arrive in the order sent.
  [[nodiscard]] virtual std::optional<protocol::CanFrame> receive() = 0;
  /// Error state and counters.
  [[nodiscard]] virtual BusStatus status() const = 0;
  /// The URI the bus was opened with (for messages).
  [[nodiscard]] virtual std::string name() const = 0;
};

/// True for a classic CAN 2.0A frame: id <= 0x7FF, length <= 8.
[[nodiscard]] bool is_valid_frame(const protocol::CanFrame& frame);

}  // namespace granular::can
