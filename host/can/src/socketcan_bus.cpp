#include "granular/can/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "granular/can/socketcan_errors.hpp"
#include "granular/common/errors.hpp"

namespace granular::can {

void apply_error_frame(BusStatus& status, std::uint32_t can_id, const std::uint8_t data[8]) {
  ++status.error_frames;
  if (can_id & CAN_ERR_BUSOFF) {
    status.state = BusState::bus_off;
    status.last_error = "bus-off";
  }
  if (can_id & CAN_ERR_RESTARTED) {
    status.state = BusState::active;
    status.last_error = "controller restarted after bus-off";
  }
  if (can_id & CAN_ERR_CRTL) {
    const unsigned char c = data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING |
             CAN_ERR_CRTL_TX_WARNING)) {
      if (status.state == BusState::active) status.state = BusState::error_passive;
      status.last_error = "controller error-passive/warning";
    }
    if (c & CAN_ERR_CRTL_ACTIVE) status.state = BusState::active;
    if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) {
      ++status.frames_dropped;
      status.last_error = "controller buffer overflow";
    }
  }
  if (can_id & CAN_ERR_ACK) status.last_error = "no ACK on transmission (no other node?)";
  if (can_id & CAN_ERR_TX_TIMEOUT) status.last_error = "transmit timeout";
  if (can_id & (CAN_ERR_PROT | CAN_ERR_BUSERROR)) status.last_error = "protocol / bus error";
}

SocketCanBus::SocketCanBus(const std::string& interface) : interface_(interface) {
  if (interface.empty() || interface.size() >= IFNAMSIZ)
    throw std::invalid_argument("socketcan: interface name '" + interface +
                                "' is empty or longer than " + std::to_string(IFNAMSIZ - 1));
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    std::string hint;
    if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT)
      hint = " (this kernel has no CAN support; load can/can-raw or use a udp: bus)";
    throw CellFault("socketcan:" + interface +
                    ": socket(AF_CAN, SOCK_RAW, CAN_RAW) failed: " + std::strerror(err) + hint);
  }
  const can_err_mask_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL |
                                    CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                    CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  (void)::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask);
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface.c_str(), interface.size() + 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw CellFault("socketcan:" + interface + ": no such CAN interface: " + std::strerror(err));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw CellFault("socketcan:" + interface + ": bind failed: " + std::strerror(err));
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

bool SocketCanBus::send(const protocol::CanFrame& frame) {
  if (!is_valid_frame(frame)) {
    ++status_.send_failures;
    status_.last_error = "send: not a classic CAN 2.0A frame (id > 0x7FF or length > 8)";
    return false;
  }
  if (status_.state == BusState::bus_off || status_.state == BusState::closed) {
    ++status_.send_failures;
    return false;
  }
  can_frame out{};
  out.can_id = frame.id;
  out.len = frame.length;
  std::memcpy(out.data, frame.data, frame.length);
  const ssize_t n = ::write(fd_, &out, sizeof out);
  if (n != static_cast<ssize_t>(sizeof out)) {
    ++status_.send_failures;
    status_.last_error = std::string("write: ") + (n < 0 ? std::strerror(errno) : "short write");
    if (n < 0 && errno == ENETDOWN) status_.state = BusState::closed;
    return false;
  }
  ++status_.frames_sent;
  return true;
}

std::optional<protocol::CanFrame> SocketCanBus::receive() {
  for (;;) {
    can_frame in{};
    const ssize_t n = ::read(fd_, &in, sizeof in);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return std::nullopt;
      if (errno == EINTR) continue;
      status_.last_error = std::string("read: ") + std::strerror(errno);
      if (errno == ENETDOWN) status_.state = BusState::closed;
      return std::nullopt;
    }
    if (n != static_cast<ssize_t>(sizeof in)) {
      ++status_.frames_dropped;
      continue;
    }
    if (in.can_id & CAN_ERR_FLAG) {
      apply_error_frame(status_, in.can_id, in.data);
      continue;
    }
    if ((in.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || in.len > CAN_MAX_DLEN) {
      ++status_.frames_dropped;
      continue;
    }
    protocol::CanFrame frame{};
    frame.id = static_cast<std::uint16_t>(in.can_id & CAN_SFF_MASK);
    frame.length = in.len;
    std::memcpy(frame.data, in.data, in.len);
    ++status_.frames_received;
    return frame;
  }
}

}  // namespace granular::can
