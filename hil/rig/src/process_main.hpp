#pragma once
// Shared by the rig's process mains (world, mcu, robot, camera): SIGTERM/SIGINT handling and
// the serve loop. Private to hil/rig.
#include <csignal>
#include <cstdio>
#include <exception>
#include <functional>

#include "granular/common/clock.hpp"

namespace granular::rig::detail {

inline volatile std::sig_atomic_t g_stop = 0;
inline void on_stop(int) {
  g_stop = 1;
}

/// SIGTERM, SIGINT and SIGHUP ask the serve loop to return (the process then exits 0).
inline void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

/// Runs the clock's periodic activities in real time until a stop signal arrives.
inline void serve_until_stopped(Clock& clock) {
  while (g_stop == 0) clock.sleep_for(std::chrono::milliseconds(2));
}

/// main() body wrapper: runs `body`, prints an exception to stderr and returns 1.
inline int run_process(const char* name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace granular::rig::detail
