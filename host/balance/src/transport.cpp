#include "granular/balance/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace granular::balance {

namespace {

std::string errno_text() {
  return std::strerror(errno);
}

/// Owns a file descriptor; the link over it is a byte stream either way.
class FdTransport final : public Transport {
 public:
  FdTransport(int fd, std::string description) : fd_(fd), description_(std::move(description)) {}
  ~FdTransport() override { ::close(fd_); }
  FdTransport(const FdTransport&) = delete;
  FdTransport& operator=(const FdTransport&) = delete;

  void write(const std::string& bytes) override {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + sent, bytes.size() - sent);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
          pollfd p{fd_, POLLOUT, 0};
          if (::poll(&p, 1, 1000) <= 0)
            throw LinkError(fmt::format("{}: write timed out", description_));
          continue;
        }
        throw LinkError(fmt::format("{}: write failed: {}", description_, errno_text()));
      }
      sent += static_cast<std::size_t>(n);
    }
  }

  std::string read_some(int timeout_ms) override {
    pollfd p{fd_, POLLIN, 0};
    int r = 0;
    do {
      r = ::poll(&p, 1, timeout_ms < 0 ? 0 : timeout_ms);
    } while (r < 0 && errno == EINTR);
    if (r < 0) throw LinkError(fmt::format("{}: poll failed: {}", description_, errno_text()));
    if (r == 0) return {};
    char buf[512];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) return std::string(buf, static_cast<std::size_t>(n));
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return {};
    if (n == 0) throw LinkError(fmt::format("{}: the balance closed the link", description_));
    throw LinkError(fmt::format("{}: read failed: {}", description_, errno_text()));
  }

  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  int fd_;
  std::string description_;
};

speed_t baud_constant(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      return B0;
  }
}

}  // namespace

std::string Endpoint::describe() const {
  if (kind == Kind::tcp) return fmt::format("tcp {}:{}", host, port);
  return fmt::format("serial {} {}", device, baud);
}

Endpoint parse_tcp_endpoint(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw UsageError(fmt::format("--tcp wants HOST:PORT, not '{}'", text));
  Endpoint e;
  e.kind = Endpoint::Kind::tcp;
  e.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  int value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc{} || end != port.data() + port.size() || value < 1 ||
      value > 65535)
    throw UsageError(fmt::format("--tcp wants a port 1..65535 after the colon, not '{}'", port));
  e.port = value;
  return e;
}

Endpoint serial_endpoint(const std::string& device, int baud) {
  if (device.empty()) throw UsageError("--device needs a serial device path");
  if (baud_constant(baud) == B0)
    throw UsageError(fmt::format(
        "--baud must be one of 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400, "
        "not {}",
        baud));
  Endpoint e;
  e.kind = Endpoint::Kind::serial;
  e.device = device;
  e.baud = baud;
  return e;
}

std::unique_ptr<Transport> open_serial(const std::string& device, int baud) {
  const std::string what = fmt::format("serial {} {}", device, baud);
  const speed_t speed = baud_constant(baud);
  if (speed == B0) throw LinkError(fmt::format("{}: unsupported baud rate", what));
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw LinkError(fmt::format("{}: cannot open: {}", what, errno_text()));
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const std::string err = errno_text();
    ::close(fd);
    throw LinkError(fmt::format("{}: not a serial port: {}", what, err));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const std::string err = errno_text();
    ::close(fd);
    throw LinkError(fmt::format("{}: cannot configure: {}", what, err));
  }
  ::tcflush(fd, TCIOFLUSH);
  return std::make_unique<FdTransport>(fd, what);
}

std::unique_ptr<Transport> open_tcp(const std::string& host, int port, int connect_timeout_ms) {
  const std::string what = fmt::format("tcp {}:{}", host, port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); rc != 0)
    throw LinkError(fmt::format("{}: cannot resolve: {}", what, ::gai_strerror(rc)));
  std::string last_error = "no address";
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd =
        ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = errno_text();
      continue;
    }
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      rc = ::poll(&p, 1, connect_timeout_ms);
      if (rc == 0) {
        ::close(fd);
        last_error = fmt::format("no connection within {} ms", connect_timeout_ms);
        continue;
      }
      int err = 0;
      socklen_t len = sizeof err;
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
      rc = err == 0 ? 0 : -1;
      errno = err;
    }
    if (rc != 0) {
      last_error = errno_text();
      ::close(fd);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::freeaddrinfo(found);
    return std::make_unique<FdTransport>(fd, what);
  }
  ::freeaddrinfo(found);
  throw LinkError(fmt::format("{}: cannot connect: {}", what, last_error));
}

std::unique_ptr<Transport> open_transport(const Endpoint& endpoint, int connect_timeout_ms) {
  if (endpoint.kind == Endpoint::Kind::tcp)
    return open_tcp(endpoint.host, endpoint.port, connect_timeout_ms);
  return open_serial(endpoint.device, endpoint.baud);
}

}  // namespace granular::balance
