// The EGM session on the HIL rig across processes, with the simulated controller's
// realistic 1 s comm timeout (labels reliability, hil): a host process that waits seconds
// between motions keeps the session alive with its keepalive; the same host, truly stopped
// (SIGSTOP: it sends nothing at all), loses it: the controller times out (ERR_UDPUC_COMM in
// its log) and the robot holds still, as the world's truth shows.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "granular/rig/child_process.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;

/// The robot process logs each comm timeout as "robot at T s: comm timeout N: ...".
const std::string kTimeoutEvent = " s: comm timeout ";

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

double distance_mm(const PoseInBase& a, const PoseInBase& b) {
  return std::hypot(a.translation_mm[0] - b.translation_mm[0],
                    a.translation_mm[1] - b.translation_mm[1],
                    a.translation_mm[2] - b.translation_mm[2]);
}

TEST(RigEgm, KeepaliveHoldsTheSessionAndAHostThatTrulyStopsLosesIt) {
  RigSettings s;
  s.dir = std::filesystem::path(GRANULAR_BINARY_DIR) / "test-rigs" /
          ("egm-keepalive-" + std::to_string(::getpid()));
  std::filesystem::remove_all(s.dir);
  std::filesystem::create_directories(s.dir);
  s.programs_dir = std::filesystem::path(GRANULAR_BINARY_DIR) / "bin";
  s.camera = false;
  ASSERT_EQ(s.egm_comm_timeout_s, 1.0) << "the rig runs with ABB's default comm timeout";
  Rig rig = Rig::start(s);
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  const auto robot_log = rig.log_file("robot");

  const auto host_log = rig.dir() / "host.log";
  ChildOptions opt;
  opt.log_path = host_log.string();
  ChildProcess host({HOLD_HOST_PROGRAM, std::to_string(rig.endpoints().egm_host_port), "15"}, opt);
  const auto deadline = clock.now() + 20s;
  while (read_all(host_log).find("moved") == std::string::npos) {
    ASSERT_TRUE(host.running()) << "the host exited: " << read_all(host_log);
    ASSERT_LT(clock.now(), deadline)
        << "the host did not finish its motion: " << read_all(host_log);
    clock.sleep_for(20ms);
  }
  // The host now waits in its clock (as for the scale); the session must survive.
  const std::size_t timeouts_at_motion = count(read_all(robot_log), kTimeoutEvent);
  const auto pose_after_motion = link.scoop_pose();
  clock.sleep_for(3s);
  const std::string during_wait = read_all(robot_log);
  EXPECT_EQ(count(during_wait, kTimeoutEvent), timeouts_at_motion)
      << "the session ended while the host was waiting:\n"
      << during_wait;
  EXPECT_LT(distance_mm(link.scoop_pose(), pose_after_motion), 0.05) << "the held robot drifted";
  EXPECT_TRUE(host.running()) << read_all(host_log);

  // The host truly stops: not one more datagram.
  ASSERT_EQ(::kill(host.pid(), SIGSTOP), 0);
  const auto pose_at_stop = link.scoop_pose();
  clock.sleep_for(2500ms);
  const std::string after_stop = read_all(robot_log);
  const std::size_t new_timeouts = count(after_stop, kTimeoutEvent) - timeouts_at_motion;
  std::printf("comm timeouts: %zu before the motion, %zu in 2.5 s of a stopped host\n",
              timeouts_at_motion, new_timeouts);
  EXPECT_GE(new_timeouts, 1u) << "the controller did not time out a silent host:\n" << after_stop;
  EXPECT_LE(new_timeouts, 3u) << "timed out more often than once per second:\n" << after_stop;
  EXPECT_NE(after_stop.find("ERR_UDPUC_COMM"), std::string::npos);
  EXPECT_LT(distance_mm(link.scoop_pose(), pose_at_stop), 0.05)
      << "the robot moved without its host";
  ::kill(host.pid(), SIGCONT);
  host.terminate(1000ms);
  EXPECT_TRUE(rig.running()) << "a rig process died: " << rig.exited_process();
}

}  // namespace
}  // namespace granular::rig
