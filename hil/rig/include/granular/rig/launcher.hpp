#pragma once
// The rig launcher: starts the rig process (granular-rig), waits until it serves and stops
// everything cleanly. `granular rig up` and the HIL tests use it; the host's cell file for
// the rig is written by cell_file.hpp (a separate library: the launcher needs no host code).
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "granular/rig/child_process.hpp"
#include "granular/rig/endpoints.hpp"

namespace granular::rig {

struct RigSettings {
  /// Working folder: the rig's log (rig.log), ready file (endpoints.yaml) and camera frames
  /// (camera/). Created.
  std::filesystem::path dir = "hil-rig";
  /// The rig executable; empty: find_rig_program().
  std::filesystem::path program;
  /// CAN transport: "udp" (user-space bus on loopback, free ports chosen), a full host/can
  /// URI ("udp:127.0.0.1:PORT_BASE", "socketcan:vcan0").
  std::string can = "udp";
  std::uint8_t node_id = 1;
  /// UDP port the host binds for EGM; 0: a free one is chosen.
  std::uint16_t egm_host_port = 0;
  /// World seed and material preset name (empty: the world's default preset).
  std::uint64_t seed = 1;
  std::string material;
  /// Material initially in the source container; <= 0: the world's default.
  double initial_mass_mg = 0.0;
  /// Seconds between camera frames; camera = false runs the rig without a camera.
  double camera_period_s = 0.5;
  bool camera = true;
  /// Run the rig in its own session so it outlives the launcher (`granular rig up --detach`);
  /// stop it with stop_detached_rig(). Otherwise the rig dies with the launching thread.
  bool detach = false;
  /// How long to wait for the rig to report that it serves.
  std::chrono::milliseconds start_timeout{15000};
};

class Rig {
 public:
  /// Starts the rig with `settings` and returns once it serves (its ready file exists).
  /// Throws granular::UsageError for bad settings and
  /// granular::CellFault when the rig exits or does not get ready within start_timeout
  /// (the message has the tail of its log).
  static Rig start(const RigSettings& settings);

  Rig(Rig&&) noexcept = default;
  Rig& operator=(Rig&&) noexcept = default;
  /// Stops the rig (stop()) unless it was started detached.
  ~Rig();

  [[nodiscard]] const RigEndpoints& endpoints() const { return endpoints_; }
  [[nodiscard]] const std::filesystem::path& log_file() const { return log_file_; }
  [[nodiscard]] pid_t pid() const { return endpoints_.pid; }
  /// True while the rig process runs.
  [[nodiscard]] bool running();
  /// SIGTERM to the rig's process group, SIGKILL after `grace`; returns the exit status
  /// (0 for a clean stop). Idempotent.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

 private:
  Rig() = default;
  std::optional<ChildProcess> process_;
  RigEndpoints endpoints_;
  std::filesystem::path log_file_;
  bool detached_ = false;
};

/// The granular-rig executable: $GRANULAR_RIG_PROGRAM if set, else granular-rig next to the
/// running executable. Throws granular::UsageError when it does not exist.
[[nodiscard]] std::filesystem::path find_rig_program();

/// Stops a rig started with detach: reads dir/endpoints.yaml, SIGTERMs its process group,
/// SIGKILLs after `grace`. Returns false when no rig from that folder is running.
bool stop_detached_rig(const std::filesystem::path& dir,
                       std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

/// `count` consecutive UDP ports on 127.0.0.1 that were free when probed (first of them).
/// Throws granular::CellFault when none are found.
[[nodiscard]] std::uint16_t find_free_udp_ports(unsigned count);

}  // namespace granular::rig
