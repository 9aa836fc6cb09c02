#include "granular/cli/control_socket.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"

namespace granular::cli {
namespace {

constexpr std::size_t kMaxRequestBytes = 256;
constexpr int kRequestTimeoutMs = 1000;
constexpr int kAnswerTimeoutMs = 2000;

sockaddr_un address_of(const std::filesystem::path& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string s = path.string();
  if (s.size() >= sizeof a.sun_path)
    throw UsageError(
        fmt::format("control socket path {} is too long for a Unix socket ({} bytes at most): set "
                    "GRANULAR_STATE_DIR to a shorter directory",
                    s, sizeof a.sun_path - 1));
  std::memcpy(a.sun_path, s.c_str(), s.size() + 1);
  return a;
}

/// Reads one line (without the newline) within `timeout_ms`; false on timeout, EOF before
/// the newline, or more than `max` bytes.
bool read_line(int fd, std::string& line, int timeout_ms, std::size_t max) {
  line.clear();
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    char ch = 0;
    const ssize_t n = ::read(fd, &ch, 1);
    if (n <= 0) return false;
    if (ch == '\n') return true;
    if (line.size() >= max) return false;
    line.push_back(ch);
  }
}

void write_all(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return;
    off += static_cast<std::size_t>(n);
  }
}

int connect_to(const std::filesystem::path& path) {
  const sockaddr_un a = address_of(path);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "socket");
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

std::filesystem::path state_directory() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("GRANULAR_STATE_DIR"); env && *env) {
    dir = env;
  } else if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg && *xdg) {
    dir = std::filesystem::path(xdg) / "granular";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    dir = std::filesystem::path(home) / ".local" / "state" / "granular";
  } else {
    dir = "granular-state";
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw UsageError(
        fmt::format("state directory {} cannot be created: {}", dir.string(), ec.message()));
  return dir;
}

std::filesystem::path control_socket_path(const std::string& cell_name) {
  std::string name = cell_name;
  for (char& ch : name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      ch = '_';
  const auto dir = state_directory() / "run";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  auto path = dir / (name + ".sock");
  (void)address_of(path);  // throws when too long
  return path;
}

ControlSocket::ControlSocket(std::filesystem::path path, std::string operation)
    : path_(std::move(path)), operation_(std::move(operation)) {
  const sockaddr_un a = address_of(path_);
  if (const int other = connect_to(path_); other >= 0) {
    std::string answer;
    write_all(other, "status\n");
    const bool answered = read_line(other, answer, kAnswerTimeoutMs, kMaxRequestBytes);
    ::close(other);
    throw UsageError(
        fmt::format("the cell is in use by another granular ({}); its control "
                    "socket is {}",
                    answered ? answer : "it does not answer", path_.string()));
  }
  ::unlink(path_.c_str());  // a socket file left by a process that died
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 ||
      ::listen(listen_fd_, 4) != 0) {
    const int err = errno;
    ::close(listen_fd_);
    throw CellFault(fmt::format("control socket {}: {}", path_.string(), std::strerror(err)));
  }
  thread_ = std::thread([this] { serve(); });
}

ControlSocket::~ControlSocket() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
  ::unlink(path_.c_str());
}

void ControlSocket::serve() {
  while (!quit_) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    answer(fd);
    ::close(fd);
  }
}

void ControlSocket::answer(int fd) {
  std::string line;
  const bool complete = read_line(fd, line, kRequestTimeoutMs, kMaxRequestBytes);
  ++requests_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (!complete) {
    write_all(fd, fmt::format("error the request must be one line of at most {} bytes, ended "
                              "by a newline within {} ms\n",
                              kMaxRequestBytes, kRequestTimeoutMs));
  } else if (line == "stop") {
    request_stop(StopReason::control_socket);
    write_all(fd, fmt::format("ok stopping {} (pid {})\n", operation_, ::getpid()));
  } else if (line == "status") {
    write_all(fd, fmt::format("ok running {} pid {}\n", operation_, ::getpid()));
  } else {
    write_all(
        fd, fmt::format("error unknown request \"{}\": the requests are stop and status\n", line));
  }
}

std::string control_request(const std::filesystem::path& path, const std::string& request) {
  const int fd = connect_to(path);
  if (fd < 0)
    throw CellFault(
        fmt::format("no granular is running on this cell (nothing listens on {})", path.string()));
  write_all(fd, request + "\n");
  std::string answer;
  const bool ok = read_line(fd, answer, kAnswerTimeoutMs, 4096);
  ::close(fd);
  if (!ok && answer.empty())
    throw CellFault(fmt::format("the granular on {} did not answer", path.string()));
  return answer;
}

}  // namespace granular::cli
