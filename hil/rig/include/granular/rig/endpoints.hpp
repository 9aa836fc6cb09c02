#pragma once
// What a running rig serves, and how the host reaches it: the same transports a real cell
// uses (a CAN bus, EGM over UDP, a camera image folder). The launcher writes this to
// DIR/endpoints.yaml once every rig process serves; `granular rig down` and the cell-file
// writer read it.
#include <sys/types.h>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace granular::rig {

struct RigEndpoints {
  /// The CAN bus the simulated board is on, as a host/can URI (udp:127.0.0.1:PORT_BASE,
  /// socketcan:vcan0).
  std::string can_uri;
  /// CAN node id of the simulated board.
  std::uint8_t node_id = 1;
  /// The host (EGM sensor) must bind this UDP port on 127.0.0.1: the simulated controller
  /// sends its EgmRobot packets there and takes the host's replies from it. 0: no robot.
  std::uint16_t egm_host_port = 0;
  /// The most end-to-end delay of the controller's EGM link (delay + jitter), ms.
  double egm_delay_ms = 0.0;
  /// Folder the simulated camera writes its PNG frames to; empty: no camera.
  std::filesystem::path camera_dir;
  /// The rig's MT-SICS balance (`--scale mt-sics`): its TCP port on 127.0.0.1 and the serial
  /// side of its pseudo-terminal; 0 and empty when the board's load cell is the scale.
  std::uint16_t balance_tcp_port = 0;
  std::string balance_device;
  /// Material preset and initial mass in the source container of the world.
  std::string material;
  double initial_mass_mg = 0.0;
  /// What a person would measure on a real cell for its cell file, as the world process
  /// reports it: density_mg_per_mm3, source_x_mm/_y_mm/_z_mm, source_diameter_mm,
  /// source_wall_mm, target_* likewise, camera_width_px, camera_height_px,
  /// camera_centre_u_px, camera_centre_v_px, camera_mm_per_px.
  std::map<std::string, double> world_facts;
  /// Pid of the launcher that supervises the rig (SIGTERM to it stops the rig).
  pid_t launcher_pid = 0;
  /// Pid of each rig process by role: world, mcu, robot, camera, balance.
  std::map<std::string, pid_t> pids;
};

/// Writes `e` as YAML to `path` atomically (a temporary file renamed into place).
/// Throws std::runtime_error when the file cannot be written.
void write_endpoints(const std::filesystem::path& path, const RigEndpoints& e);
/// Reads a file written by write_endpoints(). Throws std::runtime_error when it is missing
/// or malformed.
[[nodiscard]] RigEndpoints read_endpoints(const std::filesystem::path& path);

/// A rig process's ready file: flat `key: value` YAML that the process writes atomically
/// once it serves (write_ready_file) and the launcher reads (read_ready_file).
void write_ready_file(const std::filesystem::path& path,
                      const std::map<std::string, std::string>& values);
[[nodiscard]] std::map<std::string, std::string> read_ready_file(const std::filesystem::path& path);

}  // namespace granular::rig
