#pragma once
// Stopping a running operation on request: Ctrl-C (SIGINT), SIGTERM, or `granular stop`
// through the running process's control socket.
//
// A request only sets a process-wide flag (async-signal-safe). The operation notices it at
// its next wait on the cell's Clock: a StopGuard is a periodic activity of that clock which
// throws granular::Aborted once the flag is set. Every wait of the host (a motion streamed
// over EGM, the scale settling, a board command's Ack) runs the clock's activities, so the
// abort reaches the code that waits within one guard period; that code's callers then
// leave the cell safe (the supervisor stops the motor by a board command and records the
// dispense aborted; the robot adapter holds the arm where it is).
#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>

#include "granular/common/clock.hpp"

namespace granular {

/// Why a stop was requested.
enum class StopReason { none = 0, sigint, sigterm, control_socket };

[[nodiscard]] const char* to_string(StopReason reason);

/// An operation stopped on request (not a fault of the cell). The CLI exits 130.
class Aborted : public std::runtime_error {
 public:
  explicit Aborted(StopReason reason);
  [[nodiscard]] StopReason reason() const { return reason_; }

 private:
  StopReason reason_;
};

/// Sets the stop flag (the first reason wins). Async-signal-safe.
void request_stop(StopReason reason) noexcept;
/// The reason of the pending stop, or StopReason::none.
[[nodiscard]] StopReason stop_requested() noexcept;
/// Clears the flag (tests; a process that has handled its stop and goes on).
void clear_stop() noexcept;

/// Installs SIGINT and SIGTERM handlers: the first signal requests a stop (request_stop),
/// a second one ends the process at once with _exit(130). Idempotent.
void install_stop_signals();

/// While it lives, a periodic activity of `clock` throws Aborted (once) when a stop is
/// requested. Construct it after the session's other activities (the board's heartbeat),
/// so that they keep running. Throws Aborted at once from wait() if a stop is pending.
class StopGuard {
 public:
  static constexpr Nanoseconds kDefaultPeriod{std::chrono::milliseconds(5)};
  explicit StopGuard(Clock& clock, Nanoseconds period = kDefaultPeriod);
  ~StopGuard();
  StopGuard(const StopGuard&) = delete;
  StopGuard& operator=(const StopGuard&) = delete;
  /// Whether the guard has thrown its Aborted (it throws only once).
  [[nodiscard]] bool fired() const { return fired_; }
  /// The clock time at which the guard threw (nullopt before).
  [[nodiscard]] std::optional<Nanoseconds> fired_at() const { return fired_at_; }

 private:
  Clock& clock_;
  std::optional<Clock::ActivityId> id_;
  bool fired_ = false;
  std::optional<Nanoseconds> fired_at_;
};

/// Throws Aborted if a stop is pending (a check between steps that do not wait).
void throw_if_stop_requested();

}  // namespace granular
