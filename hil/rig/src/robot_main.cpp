// granular-rig-robot: the rig's simulated robot controller process. The simulated IRB120
// controller (hil/robot_sim) as the host's EGM peer over UDP on loopback, in real time; it
// publishes the scoop's pose (forward kinematics of its joints with the scoop TCP) on the
// physics link every cycle, which is all the world learns of the robot.
#include <CLI/CLI.hpp>

#include "granular/egm/transport.hpp"
#include "granular/motion/irb120.hpp"
#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "granular/robot_sim/simulated_controller.hpp"
#include "process_main.hpp"

int main(int argc, char** argv) {
  using namespace granular;
  return rig::detail::run_process("granular-rig-robot", [&] {
    CLI::App app{
        "granular-rig-robot: the HIL rig's simulated IRB120 controller (started by granular rig "
        "up)"};
    std::string link_path, ready_path;
    int host_port = 6510, robot_port = 0;
    app.add_option("--link", link_path, "Physics link file of the world")->required();
    app.add_option("--ready-file", ready_path, "Written once the controller serves")->required();
    app.add_option("--egm-host-port", host_port, "UDP port of the host (EGM sensor) on 127.0.0.1")
        ->check(CLI::Range(1, 65535));
    app.add_option("--egm-robot-port", robot_port,
                   "The controller's own UDP port (0: any free one)")
        ->check(CLI::Range(0, 65535));
    double comm_timeout_s = 1.0;
    app.add_option("--comm-timeout-s", comm_timeout_s,
                   "EGM communication timeout (RAPID's \\CommTimeout; ABB's default 1 s)")
        ->check(CLI::Range(0.1, 60.0));
    double cond_time_s = 600.0, delay_ms = 0.0, jitter_ms = 0.0;
    app.add_option("--cond-time-s", cond_time_s,
                   "RAPID's EGMRunJoint \\CondTime: every joint converged this long ends a "
                   "session (the RAPID loop starts the next)")
        ->check(CLI::Range(0.1, 3600.0));
    app.add_option("--delay-ms", delay_ms, "End-to-end EGM transport delay, ms")
        ->check(CLI::Range(0.0, 200.0));
    app.add_option("--jitter-ms", jitter_ms, "Most extra delay per packet and direction, ms")
        ->check(CLI::Range(0.0, 100.0));
    CLI11_PARSE(app, argc, argv);
    rig::detail::install_stop_signals();

    SteadyClock clock;
    auto link = rig::WorldLink::open(link_path, clock);
    egm::UdpTransport transport("127.0.0.1", static_cast<std::uint16_t>(robot_port));
    robot_sim::SimulatedControllerConfig config;
    config.comm_timeout = Nanoseconds{static_cast<std::int64_t>(comm_timeout_s * 1e9)};
    config.cond_time = Nanoseconds{static_cast<std::int64_t>(cond_time_s * 1e9)};
    config.transport_delay = Nanoseconds{static_cast<std::int64_t>(delay_ms * 1e6)};
    config.transport_jitter = Nanoseconds{static_cast<std::int64_t>(jitter_ms * 1e6)};
    robot_sim::SimulatedController controller(
        clock, transport, egm::Endpoint{"127.0.0.1", static_cast<std::uint16_t>(host_port)},
        config);
    const motion::Irb120 arm;

    auto publish_pose = [&] {
      const Eigen::Isometry3d pose = arm.scoop_pose_in_base(controller.joints_deg());
      rig::PoseInBase p;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
          p.rotation[static_cast<std::size_t>(r) * 3 + static_cast<std::size_t>(c)] =
              pose.linear()(r, c);
        p.translation_mm[static_cast<std::size_t>(r)] = pose.translation()(r);
      }
      link.publish_scoop_pose(p);
    };
    publish_pose();
    controller.start();
    clock.schedule_periodic(
        "robot.pose", std::chrono::milliseconds(4), [&](Nanoseconds) { publish_pose(); },
        std::chrono::milliseconds(1));
    // Session events as they happen (an operator's and the reliability tests' view of the
    // controller's state): every comm timeout and session start, at most one line per cycle.
    std::uint64_t logged_timeouts = 0, logged_sessions = 0, logged_converged = 0;
    clock.schedule_periodic(
        "robot.events", std::chrono::milliseconds(4),
        [&](Nanoseconds now) {
          if (controller.comm_timeouts() != logged_timeouts) {
            logged_timeouts = controller.comm_timeouts();
            std::fprintf(stderr, "robot at %.3f s: comm timeout %llu: %s\n",
                         std::chrono::duration<double>(now).count(),
                         static_cast<unsigned long long>(logged_timeouts),
                         controller.last_error().c_str());
          }
          if (controller.sessions_converged() != logged_converged) {
            logged_converged = controller.sessions_converged();
            std::fprintf(stderr, "robot at %.3f s: EGM session ended converged (%llu)\n",
                         std::chrono::duration<double>(now).count(),
                         static_cast<unsigned long long>(logged_converged));
          }
          if (controller.sessions_started() != logged_sessions) {
            logged_sessions = controller.sessions_started();
            std::fprintf(stderr, "robot at %.3f s: EGM session %llu started\n",
                         std::chrono::duration<double>(now).count(),
                         static_cast<unsigned long long>(logged_sessions));
          }
        },
        std::chrono::milliseconds(2));
    clock.schedule_periodic("robot.log", std::chrono::seconds(5), [&](Nanoseconds) {
      const auto q = controller.joints_deg();
      std::fprintf(
          stderr,
          "robot joints %.1f %.1f %.1f %.1f %.1f %.1f deg, sessions %llu, references %llu, "
          "comm timeouts %llu%s%s\n",
          q[0], q[1], q[2], q[3], q[4], q[5],
          static_cast<unsigned long long>(controller.sessions_started()),
          static_cast<unsigned long long>(controller.references_received()),
          static_cast<unsigned long long>(controller.comm_timeouts()),
          controller.last_error().empty() ? "" : ", last error: ", controller.last_error().c_str());
    });
    const auto local = transport.local();
    rig::write_ready_file(ready_path, {{"egm_host_port", std::to_string(host_port)},
                                       {"egm_robot_port", std::to_string(local.port)}});
    std::fprintf(stderr, "robot serving from %s to 127.0.0.1:%d\n", local.str().c_str(), host_port);
    rig::detail::serve_until_stopped(clock);
    controller.stop();
    std::fprintf(stderr, "robot stopping\n");
    return 0;
  });
}
