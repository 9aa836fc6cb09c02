#pragma once
// The in-process simulated cell: the world, the firmware application on the simulated board,
// the simulated IRB120 controller and the camera, all on one VirtualClock, connected to the
// host side's real code through in-memory transports:
//
//   EndEffectorClient --InMemoryBus-- SimulatedBoard (ADC <- world scale pan, PWM -> world)
//   EGM client + motion primitives --in-memory EGM-- SimulatedController (joints -> FK * TCP
//                                                                          -> world.step)
//   perception <- Camera <- world.render_camera_bgr
//
// The host code above the transports (the supervisor's ports) is the same code that talks
// to a real cell. Deterministic for a seed. Single-threaded: everything runs inside the
// clock's sleeps and waits (periodic activities: controller and world every 4 ms, board
// every 1 ms).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "granular/can/can_bus.hpp"
#include "granular/common/clock.hpp"
#include "granular/egm/client.hpp"
#include "granular/egm/transport.hpp"
#include "granular/robot_sim/simulated_controller.hpp"
#include "granular/supervisor/session.hpp"
#include "granular/world/world.hpp"

namespace granular::cell {

/// Fault injection on the host's links, for the reliability tests: each hook (if set) gets
/// the host's end of a link and returns what the host side uses instead (a decorator that
/// drops, corrupts, delays ... frames or datagrams). Only the links change: the world, the
/// board and the controller are untouched (the honesty rule). Hooks run once, in the
/// constructor; the cell owns what they return; `clock` is the cell's clock.
struct LinkFaults {
  std::function<std::unique_ptr<can::CanBus>(can::CanBus& host_bus, Clock& clock)> wrap_host_can;
  std::function<std::unique_ptr<egm::EgmTransport>(egm::EgmTransport& host_egm, Clock& clock)>
      wrap_host_egm;
  /// Changes the simulated controller's settings before it starts (its RAPID \CondTime,
  /// the network's delay and jitter, ...): the cell file's comm timeout and bands are in.
  std::function<void(robot_sim::SimulatedControllerConfig&)> adjust_controller;
};

class SimulatedCell final : public supervisor::CellSession {
 public:
  /// Builds the world from the cell's geometry, `options.material` (a preset name or file;
  /// empty: the cell file's material), `options.container_mg` spread by a seeded layout,
  /// then applies `options.mismatches` to the world only (world::apply_mismatches; the
  /// host side, config() and the board's commissioning, keep the nominal cell), and
  /// connects everything (the board is zeroed with the empty container and given the
  /// nominal pan dynamics, as at installation; the host connects to it and the robot goes
  /// to its start pose). Throws granular::UsageError for an unknown material, an unknown
  /// mismatch or bad options, CellFault if a component fails to come up.
  SimulatedCell(const supervisor::CellConfig& config,
                const supervisor::SimulatedCellOptions& options, const LinkFaults& faults = {});
  ~SimulatedCell() override;

  Clock& clock() override;
  [[nodiscard]] const supervisor::CellConfig& config() const override;
  supervisor::CellPorts ports() override;
  supervisor::TruthProbe* referee() override;
  std::vector<std::pair<std::string, std::string>> status() override;
  /// The board's latest telemetry and the EGM client's latest joint feedback (what the
  /// host receives, as on a real cell).
  supervisor::CellSnapshot snapshot() override;
  /// The simulated board's load cell, commissioned when the cell was built (today).
  supervisor::BalanceInfo balance_info() override;
  /// The cell file's rack: the world has a separate container at each target position, and
  /// select_target() moves the primitives' target (the world is not told: it sees only where
  /// the scoop empties).
  [[nodiscard]] int target_positions() const override;
  void select_target(int position) override;

  /// The world, for tests and benchmarks that check results against its truth.
  [[nodiscard]] const world::World& world() const;
  /// Device truth for the reliability tests (what a probe on the real cell would show):
  /// the vibration motor's PWM duty the board drives now (0: stopped), the simulated
  /// controller's joints and how many EGM comm timeouts it has had.
  [[nodiscard]] double vibration_duty() const;
  [[nodiscard]] std::array<double, 6> robot_joints_deg() const;
  [[nodiscard]] std::uint64_t robot_comm_timeouts() const;
  /// The controller's EGM sessions: started, and ended by convergence (\CondTime).
  [[nodiscard]] std::uint64_t robot_sessions_started() const;
  [[nodiscard]] std::uint64_t robot_sessions_converged() const;
  /// The host's EGM client's counters (sessions seen, resumed in a motion, ...).
  [[nodiscard]] egm::EgmClientStats egm_stats() const;

  /// The pan dynamics the board was commissioned with (read back from its calibration
  /// page): the nominal cell's, whatever the world's pan does.
  struct PanCalibration {
    double natural_frequency_hz = 0.0;
    double damping_ratio = 0.0;
  };
  [[nodiscard]] PanCalibration board_pan_calibration() const;
  /// The world mismatches in force (world/mismatch.hpp names, in the table's order).
  [[nodiscard]] const std::vector<std::string>& mismatches() const;

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

/// The backends of the `granular` CLI: the simulated cell, the GPR models, and the hardware
/// cell (CAN, EGM over UDP, camera) built from the same host-side adapters; `mismatches`
/// lists world::mismatches().
[[nodiscard]] supervisor::CellBackends cell_backends();

}  // namespace granular::cell
