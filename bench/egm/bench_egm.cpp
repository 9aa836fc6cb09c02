// EGM reply latency on loopback UDP: a scripted robot thread sends EgmRobot packets and
// times each until the host's EgmClient (in the main thread, SteadyClock, 10 us poll)
// has replied, over N cycles (default 10 000; as fast as the replies come, not 4 ms apart).
// Prints p50 / p99 / max in microseconds. Usage: bench_egm [cycles]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "granular/egm/client.hpp"

using namespace granular;
using namespace granular::egm;

int main(int argc, char** argv) {
  const std::size_t cycles = argc > 1 ? static_cast<std::size_t>(std::atol(argv[1])) : 10000;
  UdpTransport host("127.0.0.1", 0);
  UdpTransport robot("127.0.0.1", 0);
  const motion::JointsDeg q{0, 0, 0, 0, 60, 0};
  std::vector<double> rtt_us;
  rtt_us.reserve(cycles);
  std::atomic<bool> done{false};
  std::thread peer([&] {
    SteadyClock clock;
    for (std::uint32_t k = 0; k < cycles + 50 && !done.load(); ++k) {
      RobotMessage m;
      m.seqno = k;
      m.joints_deg = q;
      const std::string bytes = make_robot(m).SerializeAsString();
      const Nanoseconds t0 = clock.now();
      robot.send(bytes, host.local());
      bool got = false;
      while (!got && clock.now() - t0 < std::chrono::milliseconds(100))
        got = robot.receive().has_value();
      if (got && k < cycles)
        rtt_us.push_back(std::chrono::duration<double, std::micro>(clock.now() - t0).count());
    }
  });
  SteadyClock clock;
  clock.set_poll_period(std::chrono::microseconds(10));
  EgmClientConfig cfg{.robot = robot.local()};
  cfg.settle_timeout = std::chrono::seconds(1);
  EgmClient client(clock, host, cfg);
  motion::JointTrajectory hold(motion::kEgmPeriod, std::vector<motion::JointsDeg>(cycles, q));
  try {
    client.execute(hold);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "execute: %s\n", e.what());
  }
  done = true;
  peer.join();
  if (rtt_us.empty()) return 1;
  std::sort(rtt_us.begin(), rtt_us.end());
  auto pct = [&](double p) {
    return rtt_us[static_cast<std::size_t>(p * static_cast<double>(rtt_us.size() - 1))];
  };
  std::printf("EGM reply latency on loopback UDP over %zu cycles (robot send -> reply received):\n",
              rtt_us.size());
  std::printf("  p50 %.1f us   p99 %.1f us   max %.1f us   (replies %llu, lost %llu)\n", pct(0.5),
              pct(0.99), rtt_us.back(), static_cast<unsigned long long>(client.stats().replies),
              static_cast<unsigned long long>(client.stats().lost));
  return 0;
}
