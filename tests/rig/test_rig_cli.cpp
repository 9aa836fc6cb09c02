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
using test::dispense_on_rig;
using test::granular;
using test::has_command;
using test::read_text;
using test::RunResult;

class RigCli : public test::RigFolderTest {
 protected:
  RigCli() : RigFolderTest("cli") {}
  RunResult up() {
    return granular({"rig", "up", "--detach", "--dir", dir_.string(), "--camera-period-s", "0.2",
                     "--mass-mg", "3500", "--seed", "3"},
                    dir_ / "up.log");
  }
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

  // A short dispense, end to end across processes; the world's truth is the referee. gpr
  // with the fixture's trained store (the rig cell's simulated twin, 30 cycles): one scoop
  // and a few shakes, well under a minute of real time from the regular 3500 mg.
  const auto store = test::trained_rig_store(dir_);
  const test::RigDispense d = dispense_on_rig(
      dir_, {"dispense", "--cell", cell, "--target", "40", "--store", store.string(), "--json"},
      360000ms);
  ASSERT_EQ(d.run.status, 0) << d.run.output;
  EXPECT_NEAR(d.delivered_mg, 40.0, 1.0) << "within tolerance by the world's truth";
  // What the host measured over CAN agrees with the world's truth.
  const auto json_start = d.run.output.rfind("{\"target_mg\"");
  ASSERT_NE(json_start, std::string::npos) << d.run.output;
  const auto result = nlohmann::json::parse(
      d.run.output.substr(json_start, d.run.output.find('\n', json_start) - json_start));
  EXPECT_NEAR(result.at("dispensed_mg").get<double>(), d.delivered_mg, 0.5);
  EXPECT_EQ(result.at("strategy").get<std::string>(), "gpr");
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
  const auto store = test::trained_rig_store(dir_);
  const test::RigDispense d = dispense_on_rig(
      dir_,
      {"dispense", "--cell", cell.string(), "--target", "40", "--store", store.string(), "--json"},
      600000ms);
  ASSERT_EQ(d.run.status, 0) << d.run.output;
  EXPECT_NEAR(d.delivered_mg, 40.0, 1.0) << "within tolerance by the world's truth";
}

}  // namespace
}  // namespace granular::rig
