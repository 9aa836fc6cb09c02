#include "granular/can/udp_can_bus.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "granular/can/wire_format.hpp"
#include "granular/common/errors.hpp"

namespace granular::can {

UdpCanBus::UdpCanBus(const std::string& address, std::uint16_t port_base, unsigned slots)
    : port_base_(port_base), slots_(slots), address_text_(address) {
  in_addr addr{};
  if (inet_pton(AF_INET, address.c_str(), &addr) != 1)
    throw std::invalid_argument("udp CAN bus: '" + address + "' is not an IPv4 address");
  if (slots == 0 || static_cast<unsigned>(port_base) + slots > 65536U || port_base == 0)
    throw std::invalid_argument("udp CAN bus: port base " + std::to_string(port_base) + " with " +
                                std::to_string(slots) + " slots is out of range");
  address_be_ = addr.s_addr;
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0)
    throw CellFault(std::string("udp CAN bus: socket() failed: ") + std::strerror(errno));
  const int buffer = 1 << 20;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  for (unsigned k = 0; k < slots; ++k) {
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_addr = addr;
    local.sin_port = htons(static_cast<std::uint16_t>(port_base + k));
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) == 0) {
      local_port_ = static_cast<std::uint16_t>(port_base + k);
      return;
    }
    if (errno != EADDRINUSE) break;
  }
  const int err = errno;
  ::close(fd_);
  fd_ = -1;
  throw CellFault("udp CAN bus " + name() + ": cannot bind any of ports " +
                  std::to_string(port_base) + ".." + std::to_string(port_base + slots - 1) + ": " +
                  std::strerror(err));
}

UdpCanBus::~UdpCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

std::string UdpCanBus::name() const {
  return "udp:" + address_text_ + ":" + std::to_string(port_base_);
}

bool UdpCanBus::send(const protocol::CanFrame& frame) {
  if (!is_valid_frame(frame)) {
    ++status_.send_failures;
    status_.last_error = "send: not a classic CAN 2.0A frame (id > 0x7FF or length > 8)";
    return false;
  }
  const auto bytes = to_wire(frame);
  bool delivered_everywhere = true;
  for (unsigned k = 0; k < slots_; ++k) {
    const auto port = static_cast<std::uint16_t>(port_base_ + k);
    if (port == local_port_) continue;
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_addr.s_addr = address_be_;
    to.sin_port = htons(port);
    const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0,
                               reinterpret_cast<const sockaddr*>(&to), sizeof to);
    // ECONNREFUSED: an earlier datagram hit a free slot (ICMP port unreachable): harmless.
    if (n < 0 && errno != ECONNREFUSED) {
      delivered_everywhere = false;
      status_.last_error =
          std::string("sendto port ") + std::to_string(port) + ": " + std::strerror(errno);
    }
  }
  if (!delivered_everywhere) {
    ++status_.send_failures;
    return false;
  }
  ++status_.frames_sent;
  return true;
}

std::optional<protocol::CanFrame> UdpCanBus::receive() {
  for (;;) {
    std::uint8_t buffer[64];
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t n =
        ::recvfrom(fd_, buffer, sizeof buffer, 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return std::nullopt;
      if (errno == ECONNREFUSED || errno == EINTR) continue;
      status_.last_error = std::string("recvfrom: ") + std::strerror(errno);
      return std::nullopt;
    }
    const unsigned from_port = ntohs(from.sin_port);
    if (from_port < port_base_ || from_port >= port_base_ + slots_) {
      ++status_.frames_dropped;  // not a member of this bus
      continue;
    }
    protocol::CanFrame frame{};
    if (from_wire(buffer, static_cast<std::size_t>(n), frame) != WireResult::ok) {
      ++status_.frames_dropped;
      status_.last_error = "received a datagram that is no classic CAN frame: dropped";
      continue;
    }
    ++status_.frames_received;
    return frame;
  }
}

}  // namespace granular::can
