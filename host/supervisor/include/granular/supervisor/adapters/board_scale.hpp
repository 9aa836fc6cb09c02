#pragma once
// ScalePort over the end-effector board's client (EndEffectorClient): the same adapter for
// the in-process simulated cell, the HIL rig and a real cell.
#include <chrono>

#include "granular/endeffector/end_effector_client.hpp"

namespace granular::supervisor {
using endeffector::EndEffectorClient;
}
#include "granular/supervisor/ports.hpp"

namespace granular::supervisor {

struct BoardScaleSettings {
  /// The board's stability detector: a reading is stable once it stays within this band for
  /// `stable_hold_ms`. Tight, so that "stable" means settled to well under the tolerance.
  double stable_band_mg = 0.05;
  std::uint16_t stable_hold_ms = 300;
  std::uint16_t window_samples = 100;
  /// How long a settled reading may take before it is a cell fault.
  Nanoseconds settle_timeout{std::chrono::seconds(15)};
};

class BoardScale final : public ScalePort {
 public:
  /// `client` must be connected. Configures the board's filter and enables the actuators.
  /// Throws CellFault if the board refuses either.
  BoardScale(Clock& clock, EndEffectorClient& client, BoardScaleSettings settings = {});
  /// Waits for a stable telemetry frame received after the call. Throws CellFault on
  /// timeout, an overload or an ADC fault.
  double settled_mass_mg() override;
  /// The board's tare. Throws CellFault if refused or unanswered.
  void tare() override;
  /// Continuous vibration with the board's own timeout. A `busy` answer (the motor's thermal
  /// window is still full) is retried every 100 ms for up to 2 s. Throws CellFault if
  /// refused otherwise or still busy.
  void start_vibration(double duty_0_1, Nanoseconds duration) override;
  void stop_vibration() override;

 private:
  Clock& clock_;
  EndEffectorClient& client_;
  BoardScaleSettings settings_;
};

}  // namespace granular::supervisor
