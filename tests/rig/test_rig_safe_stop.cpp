// Ctrl-C during a real `granular dispense` against the rig, across processes (labels hil,
// slow): the motor off within 250 ms as the board drives it (a board command: the host is
// still alive, its heartbeat running, so the firmware's 200 ms failsafe cannot be what
// stops it), exit 130, the dispense recorded aborted, the arm still; then the next dispense
// on the same cell runs (its recovery first empties the scoop, confirmed with --yes).
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "granular/rig/cell_file.hpp"
#include "granular/rig/child_process.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"
#include "granular/store/store.hpp"
#include "rig_test_support.hpp"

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

bool wait_until(SteadyClock& clock, std::chrono::milliseconds timeout,
                const std::function<bool()>& pred, std::chrono::milliseconds poll = 2ms) {
  const auto deadline = clock.now() + timeout;
  while (!pred()) {
    if (clock.now() > deadline) return false;
    clock.sleep_for(poll);
  }
  return true;
}

std::vector<std::string> dispense_args(const fs::path& cell, const fs::path& store,
                                       const std::string& target, const std::string& strategy) {
  return {(fs::path(GRANULAR_BINARY_DIR) / "bin" / "granular").string(),
          "dispense",
          "--cell",
          cell.string(),
          "--target",
          target,
          "--strategy",
          strategy,
          "--store",
          store.string(),
          "--progress",
          "plain"};
}

TEST(RigSafeStop, CtrlCStopsTheMotorByACommandRecordsAbortedAndTheNextDispenseRuns) {
  RigSettings s = test::test_settings("safe-stop", true, true);
  s.seed = 3;
  s.initial_mass_mg = 3500.0;
  Rig rig = Rig::start(s);
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  const auto cell = rig.dir() / "hil.yaml";
  write_cell_file(cell, rig.endpoints());
  // The fixture's trained store: the next dispense is gpr's (a minute, not the baseline's
  // two or three).
  const auto store_path = test::trained_rig_store(rig.dir());

  const auto log = rig.dir() / "dispense-1.log";
  ChildOptions opt;
  opt.log_path = log.string();
  ChildProcess first(dispense_args(cell, store_path, "40", "baseline"), opt);
  // Baseline in the regular case: one scoop, then shakes with the motor on (sure to run the
  // motor, where gpr may land by its pour alone).
  ASSERT_TRUE(
      wait_until(clock, 240000ms, [&] { return !first.running() || link.vibration_duty() > 0.0; }))
      << "the motor never ran:\n"
      << read_all(log);
  ASSERT_TRUE(first.running()) << read_all(log);
  ASSERT_EQ(::kill(first.pid(), SIGINT), 0);
  const auto sent = clock.now();
  ASSERT_TRUE(wait_until(clock, 3000ms, [&] { return link.vibration_duty() == 0.0; }));
  const double off_ms = std::chrono::duration<double, std::milli>(clock.now() - sent).count();
  const bool alive_when_off = first.running();
  std::printf("motor off %.1f ms after SIGINT (host alive then: %s)\n", off_ms,
              alive_when_off ? "yes" : "no");
  RecordProperty("motor_off_after_sigint_ms", std::to_string(off_ms));
  EXPECT_LT(off_ms, 250.0);
  ASSERT_TRUE(wait_until(
      clock, 10000ms, [&] { return !first.running(); }, 10ms))
      << "the dispense did not exit after SIGINT";
  const std::string out1 = read_all(log);
  EXPECT_EQ(first.exit_status().value_or(-1), 130) << out1;
  EXPECT_NE(out1.find("recorded aborted"), std::string::npos) << out1;
  {
    store::TrialStore store(store_path);
    const auto d = store.dispenses();
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].state, store::DispenseState::aborted) << d[0].message;
    EXPECT_NE(d[0].message.find("SIGINT"), std::string::npos) << d[0].message;
  }
  // The arm holds where it stopped.
  const auto held = link.scoop_pose().translation_mm;
  clock.sleep_for(500ms);
  const auto now = link.scoop_pose().translation_mm;
  EXPECT_LT(std::hypot(now[0] - held[0], now[1] - held[1], now[2] - held[2]), 0.5)
      << "the arm moves after the stop";

  // The next dispense runs: it empties the scoop first (a crash-recovery motion: --yes).
  const double target_before = link.truth().in_target_mg;
  const auto log2 = rig.dir() / "dispense-2.log";
  ChildOptions opt2;
  opt2.log_path = log2.string();
  auto args = dispense_args(cell, store_path, "30", "gpr");
  args.push_back("--yes");
  args.push_back("--json");
  ChildProcess second(args, opt2);
  ASSERT_TRUE(wait_until(
      clock, 330000ms, [&] { return !second.running(); }, 20ms))
      << "the next dispense hung:\n"
      << read_all(log2);
  const std::string out2 = read_all(log2);
  ASSERT_EQ(second.exit_status().value_or(-1), 0) << out2;
  clock.sleep_for(300ms);  // the truth is published every 100 ms
  const double delivered = link.truth().in_target_mg - target_before;
  std::printf("the next dispense: %.2f mg reached the target (asked 30)\n", delivered);
  EXPECT_NEAR(delivered, 30.0, 1.0) << out2;
  {
    store::TrialStore store(store_path);
    const auto d = store.dispenses();
    ASSERT_EQ(d.size(), 2u);
    EXPECT_EQ(d[0].state, store::DispenseState::aborted);
    EXPECT_EQ(d[1].state, store::DispenseState::succeeded) << d[1].message;
  }
  (void)rig.stop();
}

}  // namespace
}  // namespace granular::rig
