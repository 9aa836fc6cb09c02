#include "granular/balance_sim/simulated_balance.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <vector>

#include "granular/balance/protocol.hpp"
#include "granular/common/clock.hpp"

namespace granular::balance_sim {

namespace {
using std::chrono::milliseconds;

/// A command that waits for stability (S, Z, T).
enum class Waiting { none, immediate, stable_weight, zero, tare };

struct Connection {
  int fd = -1;
  bool tcp = false;
  balance::LineSplitter lines;
  bool repeating = false;  ///< SIR
  Waiting waiting = Waiting::none;
  Nanoseconds wait_deadline{0};
};

void set_nonblocking(int fd) {
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
}

}  // namespace

struct SimulatedBalance::State {
  SteadyClock clock;
  int pty_master = -1;
  int pty_slave_hold = -1;  ///< keeps the pty open so the master never hangs up
  int listen_fd = -1;
  int wake[2] = {-1, -1};
  std::atomic<bool> running{false};
  std::vector<Connection> connections;
  struct Sample {
    Nanoseconds t;
    double gross_mg;
  };
  std::deque<Sample> history;
  double zero_mg = 0.0;  ///< gross load at the last zero
  double tare_mg = 0.0;
};

SimulatedBalance::SimulatedBalance(SimulatedBalanceSettings settings)
    : settings_(std::move(settings)), state_(std::make_unique<State>()) {
  if (!(settings_.update_rate_hz > 0.0) || !(settings_.readability_mg > 0.0))
    throw std::invalid_argument("simulated balance: update rate and readability must be > 0");
  if (::pipe2(state_->wake, O_CLOEXEC | O_NONBLOCK) != 0)
    throw std::runtime_error("simulated balance: pipe failed");
}

SimulatedBalance::~SimulatedBalance() {
  stop();
  for (int fd : {state_->pty_master, state_->pty_slave_hold, state_->listen_fd, state_->wake[0],
                 state_->wake[1]})
    if (fd >= 0) ::close(fd);
}

std::string SimulatedBalance::open_pty() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    if (master >= 0) ::close(master);
    throw std::runtime_error(
        fmt::format("simulated balance: no pseudo-terminal: {}", std::strerror(errno)));
  }
  char name[128];
  if (::ptsname_r(master, name, sizeof name) != 0) {
    ::close(master);
    throw std::runtime_error("simulated balance: ptsname failed");
  }
  // Raw, so that neither side's line discipline echoes or translates CR LF.
  termios tio{};
  ::tcgetattr(master, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(master, TCSANOW, &tio);
  state_->pty_slave_hold = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  set_nonblocking(master);
  state_->pty_master = master;
  Connection c;
  c.fd = master;
  state_->connections.push_back(std::move(c));
  return name;
}

int SimulatedBalance::listen_tcp(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("simulated balance: socket failed");
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 4) != 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error(
        fmt::format("simulated balance: cannot listen on port {}: {}", port, err));
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  state_->listen_fd = fd;
  return ntohs(addr.sin_port);
}

void SimulatedBalance::start() {
  if (state_->running.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void SimulatedBalance::stop() {
  if (!state_->running.exchange(false)) return;
  const char c = 'x';
  [[maybe_unused]] const auto n = ::write(state_->wake[1], &c, 1);
  thread_.join();
  for (auto& c2 : state_->connections)
    if (c2.tcp) ::close(c2.fd);
  std::erase_if(state_->connections, [](const Connection& c2) { return c2.tcp; });
}

void SimulatedBalance::run() {
  State& s = *state_;
  const auto period = std::chrono::duration_cast<Nanoseconds>(
      std::chrono::duration<double>(1.0 / settings_.update_rate_hz));
  const auto settle = std::chrono::duration_cast<Nanoseconds>(milliseconds(settings_.settle_ms));
  Nanoseconds next_tick = s.clock.now();

  auto send = [&](Connection& c, const std::string& line) {
    if (silent_) return;
    const std::string bytes = line + "\r\n";
    // Non-blocking: a host that does not read loses lines, as on a serial line.
    [[maybe_unused]] const auto n = ::write(c.fd, bytes.data(), bytes.size());
  };
  auto gross_now = [&] { return s.history.empty() ? 0.0 : s.history.back().gross_mg; };
  auto stable_now = [&] {
    if (s.history.empty() || s.history.back().t - s.history.front().t < settle) return false;
    const auto [lo, hi] = std::minmax_element(
        s.history.begin(), s.history.end(),
        [](const State::Sample& a, const State::Sample& b) { return a.gross_mg < b.gross_mg; });
    return hi->gross_mg - lo->gross_mg <= settings_.stable_band_mg;
  };
  auto value_text = [&](double net_mg) {
    const double shown = std::round(net_mg / settings_.readability_mg) * settings_.readability_mg;
    if (settings_.unit == "mg") return fmt::format("{:>10.1f} mg", shown == 0.0 ? 0.0 : shown);
    return balance::format_grams(shown) + " " + settings_.unit;
  };
  // The weight answer for the present reading, or an overload / underload.
  auto weight_line = [&]() -> std::string {
    const double gross = gross_now();
    if (gross - s.zero_mg > settings_.capacity_g * 1000.0) return "S +";
    if (gross < settings_.underload_below_mg) return "S -";
    const bool stable = stable_now();
    return fmt::format("S {} {}", stable ? "S" : "D", value_text(gross - s.zero_mg - s.tare_mg));
  };
  auto finish_waiting = [&](Connection& c, Nanoseconds now) {
    if (c.waiting == Waiting::none) return;
    if (c.waiting == Waiting::immediate) {
      send(c, weight_line());
      c.waiting = Waiting::none;
      return;
    }
    const bool stable = stable_now();
    const bool late = now >= c.wait_deadline;
    if (!stable && !late) return;
    const double gross = gross_now();
    const bool over = gross - s.zero_mg > settings_.capacity_g * 1000.0;
    const bool under = gross < settings_.underload_below_mg;
    switch (c.waiting) {
      case Waiting::stable_weight:
        if (over || under)
          send(c, over ? "S +" : "S -");
        else
          send(c, stable ? weight_line() : "S I");
        break;
      case Waiting::zero:
        if (over || under) {
          send(c, over ? "Z +" : "Z -");
        } else if (stable) {
          s.zero_mg = gross;
          s.tare_mg = 0.0;
          send(c, "Z A");
        } else {
          send(c, "Z I");
        }
        break;
      case Waiting::tare:
        if (over || under) {
          send(c, over ? "T +" : "T -");
        } else if (stable) {
          s.tare_mg = gross - s.zero_mg;
          send(c, "T S " + value_text(s.tare_mg));
        } else {
          send(c, "T I");
        }
        break;
      case Waiting::none:
      case Waiting::immediate:
        break;
    }
    c.waiting = Waiting::none;
  };
  auto handle = [&](Connection& c, const std::string& cmd, Nanoseconds now) {
    ++commands_;
    if (silent_) return;
    // Any command ends a repetition; @ also cancels what waits. Weight, zero and tare are
    // answered from the next measurement on (at most one update later), as a balance does.
    c.repeating = false;
    const auto wait_until = now + milliseconds(settings_.stable_timeout_ms);
    if (cmd == "@") {
      c.waiting = Waiting::none;
      send(c, fmt::format("I4 A \"{}\"", settings_.serial));
    } else if (cmd == "I2") {
      send(c, fmt::format("I2 A \"{} {:.4f} g\"", settings_.model, settings_.capacity_g));
    } else if (cmd == "I4") {
      send(c, fmt::format("I4 A \"{}\"", settings_.serial));
    } else if (cmd == "S" || cmd == "Z" || cmd == "T") {
      c.waiting = cmd == "S" ? Waiting::stable_weight : cmd == "Z" ? Waiting::zero : Waiting::tare;
      c.wait_deadline = wait_until;
    } else if (cmd == "SI") {
      c.waiting = Waiting::immediate;
    } else if (cmd == "SIR") {
      c.repeating = true;
    } else if (cmd == "TAC") {
      s.tare_mg = 0.0;
      send(c, "TAC A");
    } else {
      send(c, "ES");
    }
  };

  std::vector<pollfd> fds;
  while (s.running) {
    if (drop_.exchange(false)) {
      for (auto& c : s.connections)
        if (c.tcp) ::close(c.fd);
      std::erase_if(s.connections, [](const Connection& c) { return c.tcp; });
    }
    const Nanoseconds now = s.clock.now();
    if (now >= next_tick) {
      next_tick += period;
      if (next_tick <= now) next_tick = now + period;  // fell behind: no burst
      s.history.push_back({now, settings_.load_mg()});
      while (s.history.size() > 1 && now - s.history[1].t >= settle) s.history.pop_front();
      for (auto& c : s.connections) {
        finish_waiting(c, now);
        if (c.repeating) send(c, weight_line());
      }
    }
    fds.clear();
    fds.push_back({s.wake[0], POLLIN, 0});
    if (s.listen_fd >= 0) fds.push_back({s.listen_fd, POLLIN, 0});
    for (const auto& c : s.connections) fds.push_back({c.fd, POLLIN, 0});
    const auto wait_ms =
        std::max<long long>(0, std::chrono::duration_cast<milliseconds>(next_tick - now).count());
    if (::poll(fds.data(), fds.size(), static_cast<int>(wait_ms) + 1) <= 0) continue;
    std::size_t i = 1;
    if (s.listen_fd >= 0) {
      if (fds[i].revents & POLLIN) {
        const int fd = ::accept4(s.listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd >= 0) {
          Connection c;
          c.fd = fd;
          c.tcp = true;
          s.connections.push_back(std::move(c));
        }
      }
      ++i;
    }
    const std::size_t polled = fds.size() - i;
    std::vector<std::size_t> closed;
    for (std::size_t k = 0; k < polled; ++k) {
      Connection& c = s.connections[k];
      const short ev = fds[i + k].revents;
      if (!(ev & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[256];
      const ssize_t n = ::read(c.fd, buf, sizeof buf);
      if (n <= 0) {
        if (c.tcp && (n == 0 || (errno != EAGAIN && errno != EINTR))) closed.push_back(k);
        continue;
      }
      c.lines.feed(std::string_view(buf, static_cast<std::size_t>(n)));
      while (auto line = c.lines.next_line()) handle(c, *line, s.clock.now());
    }
    for (auto it = closed.rbegin(); it != closed.rend(); ++it) {
      ::close(s.connections[*it].fd);
      s.connections.erase(s.connections.begin() + static_cast<std::ptrdiff_t>(*it));
    }
  }
}

}  // namespace granular::balance_sim
