#include "granular/common/stop.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace granular {
namespace {

std::atomic<int> g_stop{0};
std::atomic<int> g_signals{0};

extern "C" void on_stop_signal(int signo) {
  if (g_signals.fetch_add(1) >= 1) _exit(130);  // a second Ctrl-C: out at once
  request_stop(signo == SIGTERM ? StopReason::sigterm : StopReason::sigint);
  static const char kNote[] =
      "\ngranular: stopping (motor off, arm held); press Ctrl-C again to quit at once\n";
  const ssize_t written = ::write(STDERR_FILENO, kNote, sizeof kNote - 1);
  (void)written;
}

}  // namespace

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::none:
      return "none";
    case StopReason::sigint:
      return "SIGINT";
    case StopReason::sigterm:
      return "SIGTERM";
    case StopReason::control_socket:
      return "granular stop";
  }
  return "?";
}

Aborted::Aborted(StopReason reason)
    : std::runtime_error(std::string("stopped on request (") + to_string(reason) + ")"),
      reason_(reason) {}

void request_stop(StopReason reason) noexcept {
  int expected = 0;
  g_stop.compare_exchange_strong(expected, static_cast<int>(reason));
}

StopReason stop_requested() noexcept {
  return static_cast<StopReason>(g_stop.load());
}

void clear_stop() noexcept {
  g_stop.store(0);
  g_signals.store(0);
}

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

StopGuard::StopGuard(Clock& clock, Nanoseconds period) : clock_(clock) {
  id_ = clock_.schedule_periodic("stop guard", period, [this](Nanoseconds now) {
    const StopReason reason = stop_requested();
    if (reason == StopReason::none || fired_) return;
    fired_ = true;
    fired_at_ = now;
    clock_.cancel(*id_);
    throw Aborted(reason);
  });
}

StopGuard::~StopGuard() {
  if (!fired_ && id_) clock_.cancel(*id_);
}

void throw_if_stop_requested() {
  if (const StopReason reason = stop_requested(); reason != StopReason::none) throw Aborted(reason);
}

}  // namespace granular
