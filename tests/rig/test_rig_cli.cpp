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

  const RunResult status = granular({"status", "--cell", cell}, dir_ / "status.log", 30000ms);
  if (status.output.find("no drivers for a hardware cell") != std::string::npos) {
    GTEST_SKIP() << "this build of granular cannot open a hardware cell: " << status.output;
  }
  ASSERT_EQ(status.status, 0) << status.output;
  std::printf("granular status against the rig:\n%s", status.output.c_str());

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

}  // namespace
}  // namespace granular::rig
