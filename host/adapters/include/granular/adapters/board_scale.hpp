#pragma once
// ScalePort over the end-effector board's client (EndEffectorClient): the same adapter for
// the in-process simulated cell, the HIL rig and a real cell.
#include <chrono>

#include "granular/endeffector/end_effector_client.hpp"

#include "granular/supervisor/ports.hpp"

namespace granular::adapters {
using endeffector::EndEffectorClient;
using supervisor::ScalePort;

struct BoardScaleSettings {
  /// The board's stability detector: a reading is stable once it stays within this band for
  /// `stable_hold_ms`. Tight, so that "stable" means settled to well under the tolerance.
  double stable_band_mg = 0.05;
  std::uint16_t stable_hold_ms = 300;
  std::uint16_t window_samples = 100;
  /// How long a settled reading may take before it is a cell fault.
  Nanoseconds settle_timeout{std::chrono::seconds(15)};
  /// Tare, vibrate and stop are re-sent this many times when the link, not the board, made
  /// them fail (no Ack in time, the bus refused the frame, or the board saw a damaged frame:
  /// wrong length / unknown identifier), after `retry_backoff`. All three are safe to repeat:
  /// a re-sent vibration restarts the same bounded pulse (the fine tuner reads the scale
  /// after it anyway), a re-sent stop or tare does what the first would have done. A refusal
  /// on the board's own grounds (busy, out of range, actuators disabled...) is not retried.
  int command_retries = 3;
  Nanoseconds retry_backoff{std::chrono::milliseconds(20)};
};

class BoardScale final : public ScalePort {
 public:
  /// `client` must be connected. Configures the board's filter and enables the actuators.
  /// Throws CellFault if the board refuses either.
  BoardScale(Clock& clock, EndEffectorClient& client, BoardScaleSettings settings = {});
  /// Waits for a stable telemetry frame received after the call. Throws CellFault on
  /// timeout, an overload or an ADC fault.
  double settled_mass_mg() override;
  /// The board's tare. Throws CellFault if refused, or still unanswered after the retries.
  void tare() override;
  /// Continuous vibration with the board's own timeout. A `busy` answer (the motor's thermal
  /// window is still full) is retried every 100 ms for up to 2 s; a `busy` answer to a start
  /// re-sent after a lost Ack (the first start may be running) stops the motor and starts
  /// again. Throws CellFault if refused otherwise or still busy.
  void start_vibration(double duty_0_1, Nanoseconds duration) override;
  void stop_vibration() override;
  /// How many commands were re-sent because the link failed them (for logs and tests).
  [[nodiscard]] int transient_retries() const { return transient_retries_; }

 private:
  template <typename Send>
  endeffector::CommandResult with_retries(Send&& send);

  Clock& clock_;
  EndEffectorClient& client_;
  BoardScaleSettings settings_;
  int transient_retries_ = 0;
};

}  // namespace granular::adapters
