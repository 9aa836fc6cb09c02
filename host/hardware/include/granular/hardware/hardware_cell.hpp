#pragma once
// The hardware cell: a CellSession that reaches a cell only over its cell file's transports
// (the board on the CAN bus URI, the robot over EGM/UDP, the camera from its device), in
// real time. The HIL rig's cell file (kind "hardware") and a real cell's are opened alike:
// `granular status|dispense --cell hil.yaml` use it when the CLI has no other hardware
// backend (with_hardware_cell()).
#include <memory>

#include "granular/egm/client.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::hardware {

class HardwareCell final : public supervisor::CellSession {
 public:
  static constexpr int kConnectAttempts = 5;
  /// Opens the CAN bus (config.can.interface) and connects to the board (identity and
  /// protocol check, heartbeat with the actuators enabled), binds the EGM port
  /// (config.robot.egm_port on all addresses) and reads the robot's feedback, and opens the
  /// camera: a folder or image file (FileCamera), else a V4L2 device; with an MT-SICS
  /// scale (config.scale), connects to the balance, which then weighs (BalanceScale) while
  /// the board keeps the vibration motor. Throws
  /// granular::UsageError for a simulated cell file and granular::CellFault when the board
  /// does not answer kConnectAttempts identity requests (250 ms each) or filter
  /// configurations (the scale's, made kConnectAttempts times), refuses the host's
  /// protocol version, the robot or the balance does not answer (within 2 s / 1 s) or a
  /// transport cannot be opened.
  explicit HardwareCell(const supervisor::CellConfig& config);
  ~HardwareCell() override;

  Clock& clock() override;
  [[nodiscard]] const supervisor::CellConfig& config() const override;
  supervisor::CellPorts ports() override;
  std::vector<std::pair<std::string, std::string>> status() override;

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

/// The EGM client's settings of a cell file's robot section: packets only from
/// robot.address (any port), its feedback timeout and reference-to-feedback bound.
[[nodiscard]] egm::EgmClientConfig egm_client_config(const supervisor::CellConfig& config);

/// Probes each part of a hardware cell separately for `granular status`: the board
/// (identity and protocol, its calibration flag, its fault counters; ready when it answers,
/// is calibrated and has no active fault), the MT-SICS balance if the cell has one, the
/// robot (an EGM session: a packet within 1 s with motors on, RAPID and EGM running) and the
/// camera (one image). A part that is down is reported with the reason; never throws for
/// one (UsageError for a simulated cell file).
[[nodiscard]] std::vector<supervisor::PartStatus> probe_hardware_cell(
    const supervisor::CellConfig& config);

/// `backends` with open_hardware set to HardwareCell (and probe_hardware to
/// probe_hardware_cell) when it has none.
[[nodiscard]] supervisor::CellBackends with_hardware_cell(supervisor::CellBackends backends);

}  // namespace granular::hardware
