// The hardware cell against the rig (label hil): the host-side CellSession reaches the rig
// only over the cell file's transports and gets a sane status, a settled scale reading of
// the material, robot motion over EGM and a camera image.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "granular/hardware/hardware_cell.hpp"
#include "granular/rig/cell_file.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/rig/world_link.hpp"
#include "rig/rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;

TEST(HardwareCellOnRig, StatusScaleRobotAndCameraOverTheCellsTransports) {
  auto settings = test::test_settings("hwcell", true, true);
  settings.initial_mass_mg = 1500.0;
  Rig rig = Rig::start(settings);
  const supervisor::CellConfig config = rig_cell_config(rig.endpoints());
  hardware::HardwareCell cell(config);

  std::map<std::string, std::string> status;
  for (const auto& [k, v] : cell.status()) status[k] = v;
  for (const auto& [k, v] : status) std::printf("%s: %s\n", k.c_str(), v.c_str());
  EXPECT_NE(status["firmware"].find("simulated"), std::string::npos) << status["firmware"];
  EXPECT_NE(status["camera"].find("640x480"), std::string::npos) << status["camera"];

  auto ports = cell.ports();
  EXPECT_EQ(ports.truth, nullptr) << "a hardware cell has no oracle";
  EXPECT_NEAR(ports.scale->settled_mass_mg(), 1500.0, 2.0)
      << "the scale reads the material in the source";

  // The robot moves over EGM: go home and the scoop pose the world sees changes.
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  const auto before = link.scoop_pose().translation_mm;
  ports.robot->go_home();
  const auto after = link.scoop_pose().translation_mm;
  const double moved_mm =
      std::hypot(after[0] - before[0], after[1] - before[1], after[2] - before[2]);
  std::printf("go_home moved the scoop %.1f mm (to %.1f, %.1f, %.1f)\n", moved_mm, after[0],
              after[1], after[2]);
  EXPECT_NEAR(after[0], config.source.floor_centre_in_base_mm[0], 30.0)
      << "home is above the source";
  EXPECT_NEAR(after[1], config.source.floor_centre_in_base_mm[1], 30.0);
  EXPECT_GT(after[2], config.source.floor_centre_in_base_mm[2] + config.source.wall_height_mm);

  const auto scene = ports.perception->assess(1500.0);
  EXPECT_GT(scene.covered_fraction, 0.0) << "the camera sees material";
}

}  // namespace
}  // namespace granular::rig
