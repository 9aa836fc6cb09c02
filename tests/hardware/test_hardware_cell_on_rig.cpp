// The hardware cell against the rig (label hil): the host-side CellSession reaches the rig
// only over the cell file's transports and gets a sane status, a settled scale reading of
// the material, robot motion over EGM and a camera image.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <thread>

#include "granular/balance_sim/simulated_balance.hpp"
#include "granular/common/errors.hpp"
#include "granular/egm/protocol.hpp"
#include "granular/egm/transport.hpp"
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

// A board fresh from flashing (blank calibration page): the cell connects and reports it,
// but refuses to weigh a dispense with it and names the command that calibrates it.
TEST(HardwareCellOnRig, AnUncalibratedBoardIsRefusedWithTheCommandThatCalibratesIt) {
  auto settings = test::test_settings("hwcell-uncal", true, true);
  settings.board_calibrated = false;
  Rig rig = Rig::start(settings);
  hardware::HardwareCell cell(rig_cell_config(rig.endpoints()));
  std::map<std::string, std::string> status;
  for (const auto& [k, v] : cell.status()) status[k] = v;
  EXPECT_NE(status["calibration"].find("NOT calibrated"), std::string::npos)
      << status["calibration"];
  try {
    (void)cell.ports();
    FAIL() << "a dispense could weigh on an uncalibrated board";
  } catch (const CellFault& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not calibrated"), std::string::npos) << what;
    EXPECT_NE(what.find("granular scale calibrate --cell"), std::string::npos) << what;
  }

  // The commissioned board of the other tests passes, and reports its pan.
  auto calibrated = test::test_settings("hwcell-cal", true, true);
  Rig rig2 = Rig::start(calibrated);
  hardware::HardwareCell cell2(rig_cell_config(rig2.endpoints()));
  EXPECT_NO_THROW((void)cell2.ports());
  bool reported = false;
  for (const auto& [k, v] : cell2.status()) {
    if (k != "calibration") continue;
    reported = true;
    EXPECT_NE(v.find("pan 0.80 Hz, damping 0.800"), std::string::npos) << v;
  }
  EXPECT_TRUE(reported);
}

// A cell file with `scale: {kind: mt-sics, tcp: ...}`: the balance (hil/balance_sim, on TCP)
// weighs, the rig's board still drives the vibration motor (the world's PWM duty shows it).
TEST(HardwareCellOnRig, AnMtSicsBalanceWeighsWhileTheBoardVibrates) {
  auto settings = test::test_settings("hwcell-balance", true, true);
  settings.initial_mass_mg = 1500.0;
  Rig rig = Rig::start(settings);
  balance_sim::SimulatedBalanceSettings bs;
  bs.load_mg = [] { return 1234.56; };  // not the board's 1500 mg: the reading says who weighed
  bs.update_rate_hz = 50.0;
  bs.settle_ms = 100;
  bs.serial = "RIG-BAL-1";
  balance_sim::SimulatedBalance balance(bs);
  const int port = balance.listen_tcp(0);
  balance.start();

  supervisor::CellConfig config = rig_cell_config(rig.endpoints());
  config.scale.kind = "mt-sics";
  config.scale.tcp = "127.0.0.1:" + std::to_string(port);
  hardware::HardwareCell cell(config);
  std::map<std::string, std::string> status;
  for (const auto& [k, v] : cell.status()) status[k] = v;
  std::printf("scale: %s\n", status["scale"].c_str());
  EXPECT_NE(status["scale"].find("serial RIG-BAL-1"), std::string::npos) << status["scale"];

  auto ports = cell.ports();
  EXPECT_NEAR(ports.scale->settled_mass_mg(), 1234.6, 1e-6) << "the balance weighs";

  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  ports.scale->start_vibration(0.5, 2s);
  const auto deadline = clock.now() + 2s;
  while (link.vibration_duty() <= 0.0 && clock.now() < deadline) clock.sleep_for(10ms);
  EXPECT_GT(link.vibration_duty(), 0.0) << "the board runs the motor";
  ports.scale->stop_vibration();
  const auto stop_deadline = clock.now() + 2s;
  while (link.vibration_duty() > 0.0 && clock.now() < stop_deadline) clock.sleep_for(10ms);
  EXPECT_EQ(link.vibration_duty(), 0.0);
}

// The cell file's robot.address filters EGM senders: an intruder on another address that
// streams EgmRobot packets (another arm pose, its own sessions) to the host's EGM port is
// counted and ignored; the robot's motion and feedback are the rig controller's alone.
TEST(HardwareCellOnRig, EgmPacketsFromAnotherAddressAreCountedAndIgnored) {
  auto settings = test::test_settings("hwcell-intruder", true, true);
  settings.initial_mass_mg = 1500.0;
  Rig rig = Rig::start(settings);
  const supervisor::CellConfig config = rig_cell_config(rig.endpoints());
  ASSERT_EQ(config.robot.address, "127.0.0.1");
  std::atomic<bool> stop{false};
  std::atomic<int> sent{0};
  egm::UdpTransport intruder("127.0.0.2", 0);
  std::thread fake([&] {
    SteadyClock own;
    for (std::uint32_t k = 0; !stop.load(); ++k) {
      egm::RobotMessage m;
      m.seqno = k % 100;  // restarts its "sessions" every 100 packets
      m.joints_deg = {40, 20, 10, 0, 30, 0};
      intruder.send(egm::make_robot(m).SerializeAsString(),
                    {"127.0.0.1", rig.endpoints().egm_host_port});
      ++sent;
      own.sleep_for(3ms);
    }
  });
  SteadyClock clock;
  auto link = WorldLink::open(rig.dir() / "world.link", clock);
  std::string egm_line;
  {
    hardware::HardwareCell cell(config);
    auto ports = cell.ports();
    ports.robot->go_home();
    const auto at = link.scoop_pose().translation_mm;
    EXPECT_NEAR(at[0], config.source.floor_centre_in_base_mm[0], 30.0) << "home above the source";
    EXPECT_NEAR(at[1], config.source.floor_centre_in_base_mm[1], 30.0);
    for (const auto& [k, v] : cell.status())
      if (k == "egm") egm_line = v;
  }
  stop = true;
  fake.join();
  std::printf("intruder sent %d packets; egm: %s\n", sent.load(), egm_line.c_str());
  ASSERT_GT(sent.load(), 100);
  const std::regex ignored(R"((\d+) packets from other senders ignored)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(egm_line, m, ignored)) << egm_line;
  EXPECT_GT(std::stoi(m[1]), 100);
  EXPECT_NE(egm_line.find(": 1 sessions"), std::string::npos)
      << "the intruder's restarts never counted: " << egm_line;
}

}  // namespace
}  // namespace granular::rig
