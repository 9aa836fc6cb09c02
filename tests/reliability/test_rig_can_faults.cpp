// CAN faults on the HIL rig across processes (labels reliability, hil): the MCU process
// damages the frames on its endpoint of the bus (`granular-rig-mcu --can-drop ...`, set by
// RigSettings::can_faults as `granular rig up` does), and a real `granular dispense` runs
// against the rig in its own process. The dispense must either succeed within tolerance by
// the world's truth (read from the physics link) or fail safely: a clear message, exit 1,
// the motor stopped, the robot still, the dispense stored as failed. The MCU's own counters
// (its log) must show that the faults really happened. And a host SIGKILLed while the motor
// runs: the firmware's heartbeat failsafe stops the motor, as the world sees it.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "granular/rig/cell_file.hpp"
#include "granular/rig/child_process.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"
#include "granular/store/store.hpp"
#include "rig/rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The counters of the MCU's last "mcu faults (...)" line: key=value pairs.
std::map<std::string, double> mcu_fault_counters(const std::string& log) {
  std::map<std::string, double> out;
  const auto at = log.rfind("mcu faults (");
  if (at == std::string::npos) return out;
  const std::string line = log.substr(at, log.find('\n', at) - at);
  const std::regex pair(R"(([a-z_]+)=([0-9.]+))");
  for (auto it = std::sregex_iterator(line.begin(), line.end(), pair); it != std::sregex_iterator();
       ++it) {
    out[(*it)[1]] = std::stod((*it)[2]);
  }
  return out;
}

fs::path fresh_dir(const std::string& name) {
  const auto dir =
      fs::path(GRANULAR_BINARY_DIR) / "test-rigs" / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

RigSettings settings(const std::string& name, bool robot_and_camera) {
  RigSettings s;
  s.dir = fresh_dir(name);
  s.programs_dir = fs::path(GRANULAR_BINARY_DIR) / "bin";
  s.robot = robot_and_camera;
  s.camera = robot_and_camera;
  s.camera_period_s = 0.5;
  return s;
}

/// Waits up to `timeout` for pred(), polling every 5 ms of a real clock.
bool wait_until(SteadyClock& clock, std::chrono::milliseconds timeout,
                const std::function<bool()>& pred) {
  const auto deadline = clock.now() + timeout;
  while (!pred()) {
    if (clock.now() > deadline) return false;
    clock.sleep_for(5ms);
  }
  return true;
}

struct RunResult {
  int status = -1;  ///< -1: killed at the timeout (it hung)
  std::string output;
};

TEST(RigCanFaults, ADispenseAcrossProcessesUnderCanFaultsAndABusOffSucceedsOrFailsSafely) {
  RigSettings s = settings("can-faults", true);
  s.seed = 9;
  s.initial_mass_mg = 2200.0;
  // A few per cent of every fault, both directions, and one bus-off of the board's
  // controller for 1 s, 20 s after the MCU serves: during the dispense (which starts a
  // second or two after the MCU and takes minutes).
  s.can_faults.drop = 0.02;
  s.can_faults.truncate = 0.02;
  s.can_faults.duplicate = 0.02;
  s.can_faults.delay = 0.05;
  s.can_faults.delay_ms = 40.0;
  s.can_faults.bus_off_at_s = 20.0;
  s.can_faults.bus_off_s = 1.0;
  s.can_faults.seed = 5;
  Rig rig = Rig::start(s);
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  const auto cell_path = rig.dir() / "hil.yaml";
  write_cell_file(cell_path, rig.endpoints());
  // The rig tests' trained store (fixture `rig_models`: the rig cell's simulated twin).
  const auto store_path = test::trained_rig_store(rig.dir());

  const double target_before_mg = link.truth().in_target_mg;
  const auto log = rig.dir() / "dispense.log";
  ChildOptions opt;
  opt.log_path = log.string();
  ChildProcess dispense({(fs::path(GRANULAR_BINARY_DIR) / "bin" / "granular").string(), "dispense",
                         "--cell", cell_path.string(), "--target", "40", "--strategy", "gpr",
                         "--store", store_path.string(), "--json"},
                        opt);
  // Wait for the end (at most 330 s; it takes 2-3.5 min: a hang fails), noting whether
  // the bus-off came while the dispense still ran.
  const auto started = clock.now();
  bool bus_off_during_dispense = false;
  while (dispense.running() && clock.now() - started < 330s) {
    if (!bus_off_during_dispense &&
        read_all(rig.log_file("mcu")).find("is bus-off") != std::string::npos) {
      bus_off_during_dispense = dispense.running();
    }
    clock.sleep_for(20ms);
  }
  const double took_s = std::chrono::duration<double>(clock.now() - started).count();
  RunResult r;
  r.status = dispense.running() ? -1 : dispense.exit_status().value_or(-1);
  dispense.terminate(1000ms);
  r.output = read_all(log);
  std::printf("granular dispense under CAN faults: exit %d after %.1f s; output:\n%s\n", r.status,
              took_s, r.output.c_str());
  ASSERT_NE(r.status, -1) << "the dispense hung";
  EXPECT_TRUE(rig.running()) << "a rig process died: " << rig.exited_process();

  clock.sleep_for(300ms);  // the truth is published every 100 ms
  const double truth_mg = link.truth().in_target_mg - target_before_mg;
  std::printf("world truth: %.2f mg reached the target\n", truth_mg);
  if (r.status == 0) {
    const auto at = r.output.rfind("{\"target_mg\"");
    ASSERT_NE(at, std::string::npos) << r.output;
    const auto result = nlohmann::json::parse(r.output.substr(at, r.output.find('\n', at) - at));
    EXPECT_TRUE(result.at("within_tolerance").get<bool>());
    EXPECT_LE(std::abs(truth_mg - 40.0), result.at("tolerance_mg").get<double>())
        << "reported as a success, but the world holds " << truth_mg << " mg";
    EXPECT_NEAR(result.at("dispensed_mg").get<double>(), truth_mg, 0.5);
  } else {
    // Failing safely: exit 1 (a cell fault) with a message, the motor stopped, the robot still.
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find("granular: "), std::string::npos) << "no clear message:\n" << r.output;
    EXPECT_EQ(link.vibration_duty(), 0.0) << "the motor still runs after the failed dispense";
    const auto held = link.scoop_pose().translation_mm;
    clock.sleep_for(500ms);
    const auto now = link.scoop_pose().translation_mm;
    EXPECT_LT(std::hypot(now[0] - held[0], now[1] - held[1], now[2] - held[2]), 0.05)
        << "the robot moves";
  }
  EXPECT_EQ(link.vibration_duty(), 0.0) << "the motor runs after the dispense";
  {
    store::TrialStore store(store_path);  // its integrity check
    EXPECT_TRUE(store.unfinished_dispenses().empty()) << "a dispense left running";
    const auto dispenses = store.dispenses();
    ASSERT_FALSE(dispenses.empty()) << "no dispense recorded";
    EXPECT_EQ(dispenses.back().state == store::DispenseState::succeeded, r.status == 0)
        << dispenses.back().message;
    if (r.status != 0) {
      EXPECT_FALSE(dispenses.back().message.empty());
    }
  }

  // The faults really happened, by the MCU's own count (its summary at stop).
  const auto statuses = rig.stop();
  EXPECT_EQ(statuses.at("mcu"), 0);
  const std::string mcu_log = read_all(rig.log_file("mcu"));
  const auto c = mcu_fault_counters(mcu_log);
  ASSERT_FALSE(c.empty()) << "no fault counters in the MCU's log:\n" << mcu_log;
  std::printf(
      "MCU fault counters: dropped %.0f truncated %.0f duplicated %.0f delayed %.0f bus-offs %.0f "
      "(%.0f ms); firmware can_malformed %.0f can_bus_off %.0f heartbeat_timeouts %.0f\n",
      c.at("dropped"), c.at("truncated"), c.at("duplicated"), c.at("delayed"), c.at("bus_offs"),
      c.at("bus_off_ms"), c.at("can_malformed"), c.at("can_bus_off"), c.at("heartbeat_timeouts"));
  EXPECT_GT(c.at("dropped"), 10);
  EXPECT_GT(c.at("truncated"), 10);
  EXPECT_GT(c.at("duplicated"), 10);
  EXPECT_GT(c.at("delayed"), 10);
  EXPECT_GT(c.at("can_malformed"), 0) << "the firmware counted no truncated command";
  EXPECT_EQ(c.at("bus_offs"), 1);
  EXPECT_GE(c.at("bus_off_ms"), 900) << "the bus-off was not about 1 s";
  EXPECT_GE(c.at("can_bus_off"), 1) << "the firmware did not see its bus-off";
  EXPECT_TRUE(bus_off_during_dispense) << "the dispense ended before the bus-off";
}

TEST(RigCanFaults, AHostKilledWhileTheMotorRunsTheFirmwareFailsafeStopsIt) {
  Rig rig = Rig::start(settings("can-killed-host", false));
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  const auto host_log = rig.dir() / "host.log";
  ChildOptions opt;
  opt.log_path = host_log.string();
  // 10 s of continuous vibration: only the failsafe can stop it within this test.
  ChildProcess host({VIBRATE_HOST_PROGRAM, rig.endpoints().can_uri,
                     std::to_string(rig.endpoints().node_id), "0.5", "10"},
                    opt);
  ASSERT_TRUE(wait_until(clock, 20000ms, [&] {
    return !host.running() || read_all(host_log).find("vibrating") != std::string::npos;
  })) << read_all(host_log);
  ASSERT_TRUE(host.running()) << "the host exited: " << read_all(host_log);
  ASSERT_TRUE(wait_until(clock, 2000ms, [&] { return link.vibration_duty() > 0.0; }))
      << "the motor never ran";
  // A live host keeps it running well past the 200 ms heartbeat timeout.
  clock.sleep_for(1000ms);
  EXPECT_GT(link.vibration_duty(), 0.0) << "the motor stopped while its host was alive";

  ASSERT_EQ(::kill(host.pid(), SIGKILL), 0);
  const auto killed_at = clock.now();
  const bool stopped = wait_until(clock, 5000ms, [&] { return link.vibration_duty() == 0.0; });
  const double after_ms =
      std::chrono::duration<double, std::milli>(clock.now() - killed_at).count();
  std::printf(
      "the motor stopped %.1f ms after the host was killed (the firmware's heartbeat timeout: 200 "
      "ms)\n",
      after_ms);
  RecordProperty("motor_stopped_after_kill_ms", std::to_string(after_ms));
  ASSERT_TRUE(stopped) << "the motor still runs 5 s after its host died";
  // The firmware's 200 ms, with generous room for a loaded machine (the 10 s vibration
  // timeout is far off: only the failsafe stops it this early).
  EXPECT_LT(after_ms, 2000.0);
  host.terminate(1000ms);

  const auto statuses = rig.stop();
  EXPECT_EQ(statuses.at("mcu"), 0);
  const auto c = mcu_fault_counters(read_all(rig.log_file("mcu")));
  ASSERT_FALSE(c.empty()) << read_all(rig.log_file("mcu"));
  EXPECT_EQ(c.at("heartbeat_timeouts"), 1)
      << "the firmware's failsafe tripped once, for the dead host";
  EXPECT_EQ(c.at("dropped") + c.at("truncated") + c.at("duplicated") + c.at("delayed"), 0)
      << "no faults were asked for";
}

}  // namespace
}  // namespace granular::rig
