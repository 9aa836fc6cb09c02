#pragma once
// Helpers of the rig tests: a fresh rig folder per test, a CAN bus monitor that decodes
// frames with the shared codec, and waiting with a deadline on a real clock.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "granular/can/bus_factory.hpp"
#include "granular/common/clock.hpp"
#include "granular/protocol/codec.hpp"
#include "granular/rig/child_process.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"

namespace granular::rig::test {

/// A fresh folder for one test's rig: under $GRANULAR_RIG_TEST_DIR if set (the VM), else
/// under the build tree.
inline std::filesystem::path rig_dir(const std::string& name) {
  const char* base = std::getenv("GRANULAR_RIG_TEST_DIR");
  const auto root = (base != nullptr && *base != '\0')
                        ? std::filesystem::path(base)
                        : std::filesystem::path(GRANULAR_BINARY_DIR) / "test-rigs";
  const auto dir = root / (name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A test with a rig of its own in a fresh folder (rig_dir(name)): whatever happened, a
/// detached rig still running there is stopped afterwards.
class RigFolderTest : public ::testing::Test {
 protected:
  explicit RigFolderTest(std::string name) : name_(std::move(name)) {}
  void SetUp() override { dir_ = rig_dir(name_); }
  void TearDown() override {
    if (rig_running_in(dir_)) stop_rig_in(dir_);
  }
  std::string name_;
  std::filesystem::path dir_;
};

/// Settings for a test rig: the programs of this build, $GRANULAR_RIG_TEST_CAN as the bus
/// (default udp; the VM test sets socketcan:vcan0), camera and robot as asked.
inline RigSettings test_settings(const std::string& name, bool robot, bool camera) {
  RigSettings s;
  s.dir = rig_dir(name);
  if (const char* p = std::getenv("GRANULAR_RIG_PROGRAMS"); p == nullptr || *p == '\0') {
    s.programs_dir = std::filesystem::path(GRANULAR_BINARY_DIR) / "bin";
  }
  if (const char* can = std::getenv("GRANULAR_RIG_TEST_CAN"); can != nullptr && *can != '\0')
    s.can = can;
  s.robot = robot;
  s.camera = camera;
  s.camera_period_s = 0.2;
  s.seed = 7;
  return s;
}

/// Waits until pred() holds, running `clock`'s activities; false at the deadline.
inline bool wait_until(Clock& clock, std::chrono::milliseconds timeout,
                       const std::function<bool()>& pred) {
  const auto deadline = clock.now() + timeout;
  while (!pred()) {
    if (clock.now() > deadline) return false;
    clock.wait_for_activity(clock.now() + std::chrono::milliseconds(1));
  }
  return true;
}

struct RunResult {
  int status = -1;
  std::string output;
};

/// Runs `granular ARGS...` of this build to completion (killed after `timeout`).
inline RunResult granular(const std::vector<std::string>& args, const std::filesystem::path& log,
                          std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
  std::vector<std::string> argv = {
      (std::filesystem::path(GRANULAR_BINARY_DIR) / "bin" / "granular").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildOptions opt;
  opt.log_path = log.string();
  ChildProcess p(argv, opt);
  SteadyClock clock;
  const auto deadline = clock.now() + timeout;
  while (p.running() && clock.now() < deadline) clock.sleep_for(std::chrono::milliseconds(10));
  RunResult r;
  r.status = p.running() ? -1 : p.exit_status().value_or(-1);
  p.terminate();
  std::ifstream f(log);
  std::stringstream ss;
  ss << f.rdbuf();
  r.output = ss.str();
  return r;
}

/// The text of a file ("" when missing).
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// True when `granular --help` lists the subcommand `name`.
inline bool has_command(const std::string& name, const std::filesystem::path& dir) {
  const RunResult help = granular({"--help"}, dir / "help.log");
  return help.status == 0 && help.output.find("\n  " + name + " ") != std::string::npos;
}

/// Where the fixture `rig_models` (test_rig_models.cpp) keeps its trained store.
inline std::filesystem::path rig_models_store_path() {
  return std::filesystem::path(GRANULAR_BINARY_DIR) / "tests" / "rig" / "rig-models.sqlite";
}

/// A copy of the fixture's trained store in `dir`, for one test's dispenses (their trials
/// and dispenses are recorded in it). Throws when the fixture has not run.
inline std::filesystem::path trained_rig_store(const std::filesystem::path& dir) {
  const auto from = rig_models_store_path();
  if (!std::filesystem::exists(from))
    throw std::runtime_error(from.string() + " is missing: CTest makes it in the fixture " +
                             "RigModels.TrainedOnTheRigCellsSimulatedTwin (ctest -R RigModels)");
  const auto to = dir / "trained.sqlite";
  std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
  return to;
}

/// `granular dispense ... --json` against the rig in `dir`: exit status, the world's truth of
/// what arrived in the target, and the output.
struct RigDispense {
  RunResult run;
  double delivered_mg = 0;
};
inline RigDispense dispense_on_rig(const std::filesystem::path& dir,
                                   const std::vector<std::string>& args,
                                   std::chrono::milliseconds timeout) {
  SteadyClock clock;
  auto link = WorldLink::open(dir / "world.link", clock);
  const double before = link.truth().in_target_mg;
  RigDispense d;
  d.run = granular(args, dir / "dispense.log", timeout);
  clock.sleep_for(std::chrono::milliseconds(300));  // the truth is published every 100 ms
  d.delivered_mg = link.truth().in_target_mg - before;
  std::printf("dispense against the rig: world truth %.2f mg in the target; output:\n%s\n",
              d.delivered_mg, d.run.output.c_str());
  return d;
}

/// A member of the rig's CAN bus that records every frame, decoded.
class BusMonitor {
 public:
  explicit BusMonitor(const std::string& uri) : bus_(can::open_bus(uri)) {}
  can::CanBus& bus() { return *bus_; }
  /// Reads every waiting frame into the record.
  void poll() {
    while (auto f = bus_->receive()) frames_.push_back(*f);
  }
  /// Decoded messages of type M received so far (from any node).
  template <typename M>
  std::vector<M> all() {
    poll();
    std::vector<M> out;
    for (const auto& f : frames_) {
      M m{};
      if (protocol::decode(f, m) == protocol::Result::ok) out.push_back(m);
    }
    return out;
  }
  void clear() {
    poll();
    frames_.clear();
  }
  const std::vector<protocol::CanFrame>& frames() {
    poll();
    return frames_;
  }
  template <typename M>
  bool send(const M& m, std::uint8_t node) {
    protocol::CanFrame f;
    return protocol::encode(m, node, f) == protocol::Result::ok && bus_->send(f);
  }

 private:
  std::unique_ptr<can::CanBus> bus_;
  std::vector<protocol::CanFrame> frames_;
};

}  // namespace granular::rig::test
