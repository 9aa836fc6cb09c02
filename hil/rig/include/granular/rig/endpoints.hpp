#pragma once
// What a running rig serves, and how the host reaches it: the same transports a real cell
// uses (a CAN bus, EGM over UDP, a camera image folder). The rig writes this to its ready
// file once every endpoint is bound; the launcher reads it and writes the host's cell file.
#include <cstdint>
#include <filesystem>
#include <string>
#include <sys/types.h>

namespace granular::rig {

struct RigEndpoints {
  /// The CAN bus the simulated board is on, as a host/can URI (udp:127.0.0.1:PORT_BASE,
  /// socketcan:vcan0).
  std::string can_uri;
  /// CAN node id of the simulated board.
  std::uint8_t node_id = 1;
  /// The host (EGM sensor) must bind this UDP port on 127.0.0.1: the simulated controller
  /// sends its EgmRobot packets there and takes the host's replies from it.
  std::uint16_t egm_host_port = 0;
  /// The simulated controller's own UDP port (source of its packets).
  std::uint16_t egm_robot_port = 0;
  /// Folder the simulated camera writes its frames to (see camera_folder.hpp).
  std::filesystem::path camera_dir;
  /// Pid (and process group) of the rig process.
  pid_t pid = 0;
};

/// Writes `e` as YAML to `path` atomically (a temporary file renamed into place).
/// Throws std::runtime_error when the file cannot be written.
void write_endpoints(const std::filesystem::path& path, const RigEndpoints& e);
/// Reads a file written by write_endpoints(). Throws std::runtime_error when it is missing
/// or malformed.
[[nodiscard]] RigEndpoints read_endpoints(const std::filesystem::path& path);

}  // namespace granular::rig
