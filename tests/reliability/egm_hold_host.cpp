// reliability_egm_hold_host: a minimal EGM host process for the rig tests. Binds
// 127.0.0.1:PORT, takes the robot's feedback, starts the keepalive, moves joint 1 by
// DELTA degrees, prints "moved" and then only holds the session (the keepalive on its own
// thread, as on a real cell; the main thread waits in its clock) until stopped or killed. A test
// SIGSTOPs it to see what a host that truly stops replying does to the robot's session.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "granular/common/clock.hpp"
#include "granular/egm/client.hpp"
#include "granular/egm/transport.hpp"
#include "granular/motion/trajectory.hpp"

int main(int argc, char** argv) {
  using namespace granular;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s PORT DELTA_DEG\n", argv[0]);
    return 2;
  }
  try {
    const auto port = static_cast<std::uint16_t>(std::stoi(argv[1]));
    const double delta_deg = std::stod(argv[2]);
    SteadyClock clock;
    egm::UdpTransport transport("127.0.0.1", port);
    egm::EgmClient client(clock, transport);
    const motion::JointsDeg start = client.read_feedback(std::chrono::seconds(5));
    client.start_keepalive(std::chrono::milliseconds(2), egm::EgmClient::KeepaliveMode::thread);
    motion::JointsDeg goal = start;
    goal[0] += delta_deg;
    const auto t =
        motion::TrajectoryPlanner(motion::Irb120(), motion::JointLimits{}, motion::ToolLimits{})
            .joint_move(start, goal);
    client.execute(t);
    std::printf("moved\n");
    std::fflush(stdout);
    for (;;) {
      clock.sleep_for(std::chrono::milliseconds(500));
      const auto& s = client.stats();
      std::printf("sessions %llu keepalive replies %llu\n",
                  static_cast<unsigned long long>(s.sessions),
                  static_cast<unsigned long long>(s.keepalive_replies));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "egm hold host: %s\n", e.what());
    return 1;
  }
}
