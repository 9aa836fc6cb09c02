#pragma once
// The rig launcher: starts the rig's processes, waits until each serves, and stops them all
// cleanly. `granular rig up` and the HIL tests use it; the host's cell file for the rig is
// written by cell_file.hpp (a separate library: the launcher needs no host code).
//
// The processes (each its own executable, next to `granular`):
//   granular-rig-world   owns the World (material, scale pan, camera rendering), steps it in
//                        real time and serves the physics link (world_link.hpp)
//   granular-rig-mcu     the firmware application on the simulated board, on a CAN bus
//   granular-rig-robot   the simulated IRB120 controller, EGM over UDP on loopback
//   granular-rig-camera  writes the world's camera images as PNG frames into a folder
//   granular-rig-balance (--scale mt-sics) an MT-SICS balance weighing the world's pan, on
//                        TCP and a pseudo-terminal
// Each runs in its own process group and dies with the thread that started it
// (PR_SET_PDEATHSIG), so no rig process outlives a failed or killed test or launcher.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "granular/rig/can_fault_plan.hpp"
#include "granular/rig/child_process.hpp"
#include "granular/rig/endpoints.hpp"

namespace granular::rig {

struct RigSettings {
  /// Working folder: logs (<role>.log), ready files, the physics link, the endpoints file
  /// (endpoints.yaml) and camera frames (camera/). Created.
  std::filesystem::path dir = "hil-rig";
  /// Folder of the rig executables; empty: find_rig_programs().
  std::filesystem::path programs_dir;
  /// CAN transport: "udp" (user-space bus on loopback, free ports chosen), or a full
  /// host/can URI ("udp:127.0.0.1:PORT_BASE", "socketcan:vcan0").
  std::string can = "udp";
  std::uint8_t node_id = 1;
  /// CAN faults the MCU process injects on its endpoint of the bus (none by default).
  CanFaultPlan can_faults;
  /// Run the simulated controller; UDP port the host binds for EGM (0: a free one).
  bool robot = true;
  std::uint16_t egm_host_port = 0;
  /// The controller's EGM communication timeout (RAPID's \CommTimeout): ABB's default 1 s.
  /// The host's EGM keepalive answers every robot packet between motions, so a session
  /// ends only when the host really stops replying.
  double egm_comm_timeout_s = 1.0;
  /// The controller's RAPID \CondTime (s): a session ends when every joint has been inside
  /// its band this long (the shipped module's 600 s; short values end a session at every
  /// wait of the host, which rides through them).
  double egm_cond_time_s = 600.0;
  /// End-to-end EGM transport delay and the most extra jitter per packet, ms (0..200,
  /// 0..100), as a real controller's network and pipeline add them.
  double egm_delay_ms = 0.0;
  double egm_jitter_ms = 0.0;
  /// The board comes commissioned for its pan (calibrated, pan dynamics identified), as
  /// installed in a cell; false: a board fresh from flashing (blank calibration page).
  bool board_calibrated = true;
  /// What weighs: "board" (the simulated board's load cell over CAN) or "mt-sics" (also a
  /// simulated MT-SICS balance, granular-rig-balance, weighing the same pan; the board keeps
  /// the vibration motor).
  std::string scale = "board";
  /// Run the camera; seconds between frames.
  bool camera = true;
  double camera_period_s = 0.5;
  /// World seed, material preset name (empty: the world's default preset) and material
  /// initially in the source container (<= 0: the world's default).
  std::uint64_t seed = 1;
  std::string material;
  double initial_mass_mg = 0.0;
  /// How long to wait for each process to report that it serves.
  std::chrono::milliseconds start_timeout{15000};
};

class Rig {
 public:
  /// Starts the rig's processes and returns once all serve; writes dir/endpoints.yaml.
  /// Throws granular::UsageError for bad settings and granular::CellFault when a process
  /// exits or does not get ready within start_timeout (the message has the tail of its
  /// log); whatever had started is stopped again.
  static Rig start(const RigSettings& settings);

  Rig(Rig&&) noexcept = default;
  Rig& operator=(Rig&&) noexcept = default;
  /// Stops every rig process (stop()).
  ~Rig();

  [[nodiscard]] const RigEndpoints& endpoints() const { return endpoints_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  /// The log file of a role ("world", "mcu", "robot", "camera", "balance").
  [[nodiscard]] std::filesystem::path log_file(const std::string& role) const;
  /// Empty while every process runs, else the role of one that exited.
  [[nodiscard]] std::string exited_process();
  [[nodiscard]] bool running() { return exited_process().empty(); }
  /// Stops the processes (camera, robot, MCU, then the world): SIGTERM to each group, SIGKILL
  /// after `grace`. Returns the exit status of each by role (0 for a clean stop). Idempotent.
  std::map<std::string, int> stop(
      std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

 private:
  Rig() = default;
  std::vector<std::pair<std::string, ChildProcess>> processes_;
  std::map<std::string, int> statuses_;
  RigEndpoints endpoints_;
  std::filesystem::path dir_;
};

/// The folder of the rig executables: $GRANULAR_RIG_PROGRAMS if set, else the folder of the
/// running executable. Throws granular::UsageError when granular-rig-world is not there.
[[nodiscard]] std::filesystem::path find_rig_programs();

/// Stops a rig whose launcher runs in the background (`granular rig up --detach`): reads
/// dir/endpoints.yaml, SIGTERMs the launcher (which stops its processes), then SIGKILLs any
/// rig process left after `grace`. Returns false when no rig from that folder is running.
bool stop_rig_in(const std::filesystem::path& dir,
                 std::chrono::milliseconds grace = std::chrono::milliseconds(5000));

/// True when dir/endpoints.yaml names a launcher or rig process that still runs.
[[nodiscard]] bool rig_running_in(const std::filesystem::path& dir);

/// `count` consecutive UDP ports on 127.0.0.1 that were free when probed (first of them).
/// Throws granular::CellFault when none are found.
[[nodiscard]] std::uint16_t find_free_udp_ports(unsigned count);

}  // namespace granular::rig
