// The whole rig across processes (label hil): world, MCU, robot controller and camera each
// serve over the transport a real cell uses (CAN bus, EGM over UDP, a PNG folder), the cell
// file the launcher writes loads in the supervisor and points at them, and everything stops.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "granular/egm/protocol.hpp"
#include "granular/egm/transport.hpp"
#include "granular/perception/camera.hpp"
#include "granular/rig/cell_file.hpp"
#include "granular/rig/launcher.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "rig_test_support.hpp"

namespace granular::rig {
namespace {

using namespace std::chrono_literals;
using test::wait_until;

TEST(RigFull, EveryProcessServesItsTransportAndTheCellFilePointsAtThem) {
  Rig rig = Rig::start(test::test_settings("full", true, true));
  const RigEndpoints e = rig.endpoints();
  ASSERT_EQ(e.pids.size(), 4U);
  ASSERT_NE(e.egm_host_port, 0);
  SteadyClock clock;

  // EGM: the controller streams EgmRobot packets to the host's port every 4 ms, from the
  // home joints (0, 0, 0, 0, 60, 0) deg.
  egm::UdpTransport egm_host("127.0.0.1", e.egm_host_port);
  std::vector<egm::RobotStatus> packets;
  ASSERT_TRUE(wait_until(clock, 3000ms,
                         [&] {
                           while (auto d = egm_host.receive()) {
                             if (auto st = egm::parse_robot(d->bytes)) packets.push_back(*st);
                           }
                           return packets.size() >= 20;
                         }))
      << "EGM packets received: " << packets.size();
  for (std::size_t i = 1; i < packets.size(); ++i)
    EXPECT_GT(packets[i].seqno, packets[i - 1].seqno);
  EXPECT_NEAR(packets.back().feedback_deg[4], 60.0, 0.5);
  EXPECT_TRUE(packets.back().motors_on);

  // Camera: PNG frames of the source container in the folder, read as the host reads them.
  perception::FileCamera camera(e.camera_dir);
  cv::Mat image;
  ASSERT_TRUE(wait_until(clock, 3000ms, [&] {
    try {
      image = camera.capture();
      return !image.empty();
    } catch (const std::exception&) {
      return false;
    }
  }));
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 480);
  EXPECT_EQ(image.type(), CV_8UC3);
  const auto first = camera.last_file();
  EXPECT_TRUE(wait_until(clock, 3000ms, [&] {
    (void)camera.capture();
    return camera.last_file() != first;
  })) << "the camera keeps writing new frames";

  // The cell file: a hardware cell at the rig's endpoints, which the supervisor loads.
  const auto cell_path = rig.dir() / "hil.yaml";
  write_cell_file(cell_path, e);
  const supervisor::CellConfig cell = supervisor::load_cell_file(cell_path);
  EXPECT_EQ(cell.kind, "hardware");
  EXPECT_EQ(cell.can.interface, e.can_uri);
  EXPECT_EQ(cell.can.node_id, e.node_id);
  EXPECT_EQ(cell.robot.address, "127.0.0.1");
  EXPECT_EQ(cell.robot.egm_port, e.egm_host_port);
  EXPECT_EQ(cell.camera.device, e.camera_dir.string());
  EXPECT_EQ(cell.material.name, e.material);
  EXPECT_DOUBLE_EQ(cell.camera.mm_per_px, 32.5 / 200.0);

  const auto pids = e.pids;
  const auto statuses = rig.stop();
  for (const auto& [role, pid] : pids) {
    EXPECT_EQ(statuses.at(role), 0) << role << " did not stop cleanly";
    EXPECT_FALSE(process_group_alive(pid)) << role << " left a process behind";
  }
}

}  // namespace
}  // namespace granular::rig
