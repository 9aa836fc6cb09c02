// `granular teach` against a simulated robot controller over UDP (the EGM peer the rig
// runs), and `granular cell check`'s exit on a bad cell file.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include "common/cli_runner.hpp"
#include "common/scratch.hpp"
#include "granular/adapters/teach.hpp"
#include "granular/cli/cell_commands.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/transport.hpp"
#include "granular/robot_sim/simulated_controller.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace gsv = granular::supervisor;

namespace {

std::string run(const std::vector<std::string>& args) {
  return granular::testing::run_cli([](CLI::App& app) { granular::cli::add_cell_commands(app); },
                                    args);
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A free UDP port on the loopback (bound and released).
std::uint16_t free_port() {
  granular::egm::UdpTransport probe("127.0.0.1", 0);
  return probe.local().port;
}

}  // namespace

TEST(TeachCommand, WritesTheArmsPositionIntoTheCellFileAndKeepsTheOldOne) {
  const std::uint16_t host_port = free_port();
  gsv::CellConfig cell = gsv::builtin_simulated_cell();
  cell.kind = "hardware";
  cell.name = "teach-lab";
  cell.robot.egm_port = host_port;
  const std::string original = "# the lab's cell\n" + gsv::to_yaml(cell);
  const auto file = granular::testing::scratch_file("teach.yaml");
  std::ofstream(file) << original;

  // The controller holds the arm where an operator jogged it.
  granular::robot_sim::SimulatedControllerConfig rc;
  rc.initial_joints_deg = {35.0, 20.0, 10.0, 0.0, 60.0, 35.0};
  granular::robot_sim::UdpRobotSimulator sim({"127.0.0.1", 0}, {"127.0.0.1", host_port}, rc);
  std::atomic<bool> stop{false};
  std::thread peer([&] { sim.run(stop, std::chrono::seconds(20)); });
  std::string out;
  try {
    out = run({"teach", "--cell", file.string(), "--point", "target"});
  } catch (...) {
    stop = true;
    peer.join();
    throw;
  }
  stop = true;
  peer.join();
  EXPECT_NE(out.find("taught target.floor_centre_in_base_mm"), std::string::npos) << out;
  const Eigen::Vector3d expected =
      granular::adapters::scoop_origin_in_base(cell, rc.initial_joints_deg);
  const gsv::CellConfig taught = gsv::load_cell_file(file);
  EXPECT_NEAR(taught.target.floor_centre_in_base_mm[0], expected.x(), 0.2);
  EXPECT_NEAR(taught.target.floor_centre_in_base_mm[1], expected.y(), 0.2);
  EXPECT_NEAR(taught.target.floor_centre_in_base_mm[2], expected.z(), 0.2);
  EXPECT_EQ(read(file.string() + ".bak"), original);
  EXPECT_EQ(read(file).rfind("# the lab's cell\n", 0), 0u);
}

TEST(TeachCommand, RefusesASimulatedCellAndABadPoint) {
  const auto file = granular::testing::scratch_file("sim.yaml");
  std::ofstream(file) << gsv::to_yaml(gsv::builtin_simulated_cell());
  EXPECT_THROW(run({"teach", "--cell", file.string(), "--point", "source"}), granular::UsageError);
  EXPECT_THROW(run({"teach", "--cell", file.string(), "--point", "lamp"}), granular::UsageError);
  EXPECT_THROW(run({"teach", "--cell", "/nonexistent.yaml", "--point", "home"}),
               granular::UsageError);
}

TEST(CellCheckCommand, ExitsGoodForTheDefaultCellAndBadWithTheKeyToChange) {
  const auto good = granular::testing::scratch_file("good.yaml");
  std::ofstream(good) << gsv::to_yaml(gsv::builtin_simulated_cell());
  const std::string ok = run({"cell", "check", "--cell", good.string()});
  EXPECT_NE(ok.find("every primitive plans"), std::string::npos) << ok;
  gsv::CellConfig far = gsv::builtin_simulated_cell();
  far.target.floor_centre_in_base_mm = {900.0, 300.0, 100.0};
  const auto bad = granular::testing::scratch_file("bad.yaml");
  std::ofstream(bad) << gsv::to_yaml(far);
  try {
    (void)run({"cell", "check", "--cell", bad.string()});
    FAIL() << "a target out of reach passed the check";
  } catch (const granular::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("problem(s)"), std::string::npos) << e.what();
  }
}
