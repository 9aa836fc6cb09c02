// `granular` against the rig, as a person uses it (label hil): `granular rig up --detach`,
// `granular status --cell hil.yaml`, a short `granular dispense --cell hil.yaml` end to end
// across processes, `granular rig down`; nothing left running afterwards.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using test::granular;
using test::RunResult;

/// True when `granular --help` lists the subcommand `name`.
bool has_command(const std::string& name, const std::filesystem::path& dir) {
  const RunResult help = granular({"--help"}, dir / "help.log");
  return help.status == 0 && help.output.find("\n  " + name + " ") != std::string::npos;
}

class RigCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::rig_dir("cli"); }
  void TearDown() override {
    // Whatever happened, stop the detached rig.
    if (rig_running_in(dir_)) stop_rig_in(dir_);
  }
  RunResult up() {
    return granular({"rig", "up", "--detach", "--dir", dir_.string(), "--camera-period-s", "0.2",
                     "--mass-mg", "3500", "--seed", "3"},
                    dir_ / "up.log");
  }
  std::filesystem::path dir_;
};

TEST_F(RigCli, UpDetachedServesUntilDownAndLeavesNothing) {
  const RunResult r = up();
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("cell file: "), std::string::npos) << r.output;
  ASSERT_TRUE(std::filesystem::exists(dir_ / "hil.yaml"));
  const RigEndpoints e = read_endpoints(dir_ / "endpoints.yaml");
  ASSERT_EQ(e.pids.size(), 4U);
  for (const auto& [role, pid] : e.pids) EXPECT_TRUE(process_group_alive(pid)) << role;
  EXPECT_DOUBLE_EQ(e.initial_mass_mg, 3500.0);

  // A second rig in the same folder is refused while the first runs.
  EXPECT_EQ(up().status, 2);

  const RunResult down = granular({"rig", "down", "--dir", dir_.string()}, dir_ / "down.log");
  EXPECT_EQ(down.status, 0) << down.output;
  SteadyClock clock;
  for (const auto& [role, pid] : e.pids) {
    EXPECT_TRUE(test::wait_until(clock, 3000ms, [&, p = pid] { return !process_group_alive(p); }))
        << role;
  }
  EXPECT_TRUE(test::wait_until(clock, 3000ms, [&] { return !process_group_alive(e.launcher_pid); }))
      << "the launcher (its own session and group) is still running";
  EXPECT_EQ(granular({"rig", "down", "--dir", dir_.string()}, dir_ / "down2.log").status, 2)
      << "rig down without a rig is a usage error";
}

TEST_F(RigCli, BadCanFaultOptionsAreRefusedByNameAndNothingStarts) {
  const RunResult drop = granular(
      {"rig", "up", "--detach", "--dir", dir_.string(), "--can-drop", "2"}, dir_ / "bad1.log");
  EXPECT_EQ(drop.status, 2) << drop.output;
  EXPECT_NE(drop.output.find("--can-drop must be a probability in [0, 1], not 2"),
            std::string::npos)
      << drop.output;
  const RunResult delay =
      granular({"rig", "up", "--dir", dir_.string(), "--can-delay", "0.1"}, dir_ / "bad2.log");
  EXPECT_EQ(delay.status, 2) << delay.output;
  EXPECT_NE(delay.output.find("--can-delay needs --can-delay-ms"), std::string::npos)
      << delay.output;
  EXPECT_FALSE(rig_running_in(dir_));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "endpoints.yaml"));
}

TEST_F(RigCli, StatusAndAShortDispenseAgainstTheRig) {
  if (!has_command("dispense", dir_) || !has_command("status", dir_)) {
    GTEST_SKIP() << "this build of granular has no status/dispense commands";
  }
  const RunResult r = up();
  ASSERT_EQ(r.status, 0) << r.output;
  const auto cell = (dir_ / "hil.yaml").string();

  const RunResult status =
      granular({"status", "--cell", cell, "--store", (dir_ / "store.sqlite").string()},
               dir_ / "status.log", 30000ms);
  if (status.output.find("no drivers for a hardware cell") != std::string::npos) {
    GTEST_SKIP() << "this build of granular cannot open a hardware cell: " << status.output;
  }
  std::printf("granular status against the rig:\n%s", status.output.c_str());
  // Every part of the rig is up; a fresh store has no trained models, so status says so and
  // exits 1 naming only them.
  for (const char* part : {"board: ready: ", "robot: ready: ", "camera: ready: ", "store: ready: "})
    EXPECT_NE(status.output.find(part), std::string::npos) << part << "\n" << status.output;
  EXPECT_NE(status.output.find("calibrated, faults active 0x0000"), std::string::npos)
      << status.output;
  EXPECT_NE(status.output.find("not ready: models"), std::string::npos) << status.output;
  ASSERT_EQ(status.status, 1) << status.output;

  // A short dispense, end to end across processes; the world's truth is the referee.
  SteadyClock clock;
  auto link = WorldLink::open(dir_ / "world.link", clock);
  const double target_before = link.truth().in_target_mg;
  // The baseline strategy needs no trained models (gpr would first collect training trials).
  // A regular case (3500 mg, no pile strokes): baseline shakes 40 mg from one scoop in 2-3.5 min
  // of real time (130-195 s measured, some 50 shakes; from a 1500 mg edge case it builds the pile
  // first: over 4 min). The test runs alone (RUN_SERIAL); the limit leaves room for a slower
  // machine.
  const RunResult d = granular({"dispense", "--cell", cell, "--target", "40", "--strategy",
                                "baseline", "--store", (dir_ / "store.sqlite").string(), "--json"},
                               dir_ / "dispense.log", 360000ms);
  ASSERT_EQ(d.status, 0) << d.output;
  clock.sleep_for(300ms);  // the truth is published every 100 ms
  const double delivered_mg = link.truth().in_target_mg - target_before;
  std::printf("dispense against the rig: world truth %.2f mg in the target; output:\n%s\n",
              delivered_mg, d.output.c_str());
  EXPECT_GT(delivered_mg, 30.0) << "material must have reached the target container";
  EXPECT_LT(delivered_mg, 50.0);
  // What the host measured over CAN agrees with the world's truth.
  const auto json_start = d.output.rfind("{\"target_mg\"");
  ASSERT_NE(json_start, std::string::npos) << d.output;
  const auto result = nlohmann::json::parse(
      d.output.substr(json_start, d.output.find('\n', json_start) - json_start));
  EXPECT_NEAR(result.at("dispensed_mg").get<double>(), delivered_mg, 0.5);
}

/// The text of a file ("" when missing).
std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// `granular dispense ... --json` against the rig: exit status, the world's truth of what
/// arrived in the target, and the output.
struct RigDispense {
  RunResult run;
  double delivered_mg = 0;
};
RigDispense dispense_on_rig(const std::filesystem::path& dir, const std::vector<std::string>& args,
                            std::chrono::milliseconds timeout) {
  SteadyClock clock;
  auto link = WorldLink::open(dir / "world.link", clock);
  const double before = link.truth().in_target_mg;
  RigDispense d;
  d.run = granular(args, dir / "dispense.log", timeout);
  clock.sleep_for(300ms);  // the truth is published every 100 ms
  d.delivered_mg = link.truth().in_target_mg - before;
  std::printf("dispense against the rig: world truth %.2f mg in the target; output:\n%s\n",
              d.delivered_mg, d.run.output.c_str());
  return d;
}

// A fresh store on a hardware cell: `granular dispense --target 50` trains first and then
// dispenses in the same process (the training session's EGM port and CAN socket are free
// again before the dispense opens its own), while the controller ends an EGM session at
// every half second the host holds still (RAPID \CondTime 0.5 s) and its loop starts the
// next. 16 training cycles (the models need 8 trials of each kind; a cycle whose scoop
// comes up (nearly) empty makes no pour trial) and no pile strokes:
// the rig's cell file with limits.max_pile_strokes 0, a regular case (3500 mg).
TEST_F(RigCli, AFreshStoreTrainsThenDispensesInOneProcessWithSessionsEndingEveryHalfSecond) {
  if (!has_command("dispense", dir_)) GTEST_SKIP() << "no dispense command";
  const RunResult r =
      granular({"rig", "up", "--detach", "--dir", dir_.string(), "--camera-period-s", "0.2",
                "--mass-mg", "3500", "--seed", "5", "--egm-cond-time-s", "0.5"},
               dir_ / "up.log");
  ASSERT_EQ(r.status, 0) << r.output;
  std::string text = read_text(dir_ / "hil.yaml");
  const std::string strokes = "max_pile_strokes: 12";
  ASSERT_NE(text.find(strokes), std::string::npos) << text;
  text.replace(text.find(strokes), strokes.size(), "max_pile_strokes: 0");
  const auto cell = dir_ / "quick.yaml";
  std::ofstream(cell) << text;
  const RigDispense d =
      dispense_on_rig(dir_,
                      {"dispense", "--cell", cell.string(), "--target", "50", "--train-trials",
                       "16", "--store", (dir_ / "fresh.sqlite").string(), "--yes", "--json"},
                      1500000ms);
  EXPECT_EQ(d.run.output.find("Address already in use"), std::string::npos);
  ASSERT_EQ(d.run.status, 0) << d.run.output;
  EXPECT_NE(d.run.output.find("collecting 16 training"), std::string::npos) << d.run.output;
  EXPECT_NEAR(d.delivered_mg, 50.0, 1.0) << "within tolerance by the world's truth";
  const std::string robot_log = read_text(dir_ / "robot.log");
  EXPECT_NE(robot_log.find("ended converged"), std::string::npos)
      << "sessions must have ended on convergence:\n"
      << robot_log.substr(0, 2000);
}

// The controller's link with 80 ms end to end plus up to 8 ms jitter per packet: the rig's
// cell file widens the reference-to-feedback bound for it (robot.max_reference_deviation_deg)
// and a whole dispense lands within tolerance.
TEST_F(RigCli, AWholeDispenseOverAnEightyMillisecondLinkWithJitter) {
  if (!has_command("dispense", dir_)) GTEST_SKIP() << "no dispense command";
  const RunResult r =
      granular({"rig", "up", "--detach", "--dir", dir_.string(), "--camera-period-s", "0.2",
                "--mass-mg", "3500", "--seed", "3", "--egm-delay-ms", "80", "--egm-jitter-ms", "8"},
               dir_ / "up.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto cell = dir_ / "hil.yaml";
  EXPECT_NE(read_text(cell).find("max_reference_deviation_deg: 27.6"), std::string::npos)
      << read_text(cell);
  const RigDispense d =
      dispense_on_rig(dir_,
                      {"dispense", "--cell", cell.string(), "--target", "40", "--strategy",
                       "baseline", "--store", (dir_ / "store.sqlite").string(), "--json"},
                      600000ms);
  ASSERT_EQ(d.run.status, 0) << d.run.output;
  EXPECT_NEAR(d.delivered_mg, 40.0, 1.0) << "within tolerance by the world's truth";
}

}  // namespace
}  // namespace granular::rig
