// The rig with a laboratory balance (label hil): `granular rig up --scale mt-sics` runs the
// rig's simulated MT-SICS balance on the world's pan and writes a cell file that weighs on it
// (`scale: {kind: mt-sics, tcp: ...}`) while the board drives the vibration motor over CAN;
// a whole `granular dispense` through it lands within +/-1 mg by the world's truth.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using test::granular;
using test::RunResult;

class RigBalance : public test::RigFolderTest {
 protected:
  RigBalance() : RigFolderTest("balance") {}
};

TEST_F(RigBalance, ADispenseWeighedByTheBalanceLandsWithinTolerance) {
  const RunResult up =
      granular({"rig", "up", "--detach", "--dir", dir_.string(), "--scale", "mt-sics",
                "--camera-period-s", "0.2", "--mass-mg", "3500", "--seed", "3"},
               dir_ / "up.log");
  ASSERT_EQ(up.status, 0) << up.output;
  const RigEndpoints e = read_endpoints(dir_ / "endpoints.yaml");
  ASSERT_EQ(e.pids.count("balance"), 1U) << "the rig runs its balance";
  ASSERT_NE(e.balance_tcp_port, 0);
  EXPECT_EQ(e.balance_device.rfind("/dev/pts/", 0), 0U) << e.balance_device;
  const auto cell_path = dir_ / "hil.yaml";
  const supervisor::CellConfig cell = supervisor::load_cell_file(cell_path);
  EXPECT_EQ(cell.scale.kind, "mt-sics");
  EXPECT_EQ(cell.scale.tcp, "127.0.0.1:" + std::to_string(e.balance_tcp_port));
  EXPECT_EQ(cell.can.interface, e.can_uri) << "the board is still on the bus (the motor)";

  // The balance weighs the world's pan, zeroed with the empty container: the material.
  const RunResult info =
      granular({"scale", "info", "--cell", cell_path.string()}, dir_ / "info.log");
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("\"kind\":\"mt-sics\""), std::string::npos) << info.output;
  const RunResult read =
      granular({"scale", "read", "--cell", cell_path.string(), "--samples", "3", "--json"},
               dir_ / "read.log");
  ASSERT_EQ(read.status, 0) << read.output;
  const auto first = nlohmann::json::parse(read.output.substr(0, read.output.find('\n')));
  EXPECT_NEAR(first.at("mass_mg").get<double>(), 3500.0, 2.0) << read.output;

  SteadyClock clock;
  auto link = WorldLink::open(dir_ / "world.link", clock);
  const double target_before = link.truth().in_target_mg;
  // Baseline (40 mg from 3500 mg: about 2-3 min of real time), not gpr: its shakes are
  // sure to run the motor, which the board drives while the balance weighs.
  const RunResult d =
      granular({"dispense", "--cell", cell_path.string(), "--target", "40", "--strategy",
                "baseline", "--store", (dir_ / "store.sqlite").string(), "--json"},
               dir_ / "dispense.log", 360000ms);
  ASSERT_EQ(d.status, 0) << d.output;
  clock.sleep_for(300ms);  // the truth is published every 100 ms
  const double delivered_mg = link.truth().in_target_mg - target_before;
  std::printf("dispense weighed by the rig's balance: world truth %.2f mg; output:\n%s\n",
              delivered_mg, d.output.c_str());
  EXPECT_NEAR(delivered_mg, 40.0, 1.0) << "by the world's truth";
  const auto json_start = d.output.rfind("{\"target_mg\"");
  ASSERT_NE(json_start, std::string::npos) << d.output;
  const auto result = nlohmann::json::parse(
      d.output.substr(json_start, d.output.find('\n', json_start) - json_start));
  EXPECT_NEAR(result.at("dispensed_mg").get<double>(), delivered_mg, 0.5)
      << "what the balance weighed agrees with the truth";
  EXPECT_NEAR(result.at("source_mg").get<double>(), 3500.0, 2.0)
      << "the source mass is the material's (a regular case, not the container's weight)";
  EXPECT_GT(result.at("shakes").get<int>(), 0) << "the board ran the motor";
}

}  // namespace
}  // namespace granular::rig
