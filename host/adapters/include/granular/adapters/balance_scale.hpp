#pragma once
// ScalePort over a laboratory balance that speaks MT-SICS (host/balance), for a cell whose
// file says `scale: {kind: mt-sics, ...}`. The balance weighs; the vibration motor stays on
// the end-effector board, so start/stop_vibration go to the board's ScalePort.
#include <chrono>

#include "granular/balance/client.hpp"
#include "granular/common/clock.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::adapters {

struct BalanceScaleSettings {
  /// How long a settled reading may take before it is a cell fault. The balance answers `S`
  /// with `S I` when it found no stability within its own timeout; `S` is asked again until
  /// this one runs out.
  Nanoseconds settle_timeout{std::chrono::seconds(15)};
  /// Pause before asking `S` again after `S I`.
  Nanoseconds retry_pause{std::chrono::milliseconds(100)};
};

class BalanceScale final : public supervisor::ScalePort {
 public:
  /// `balance` must be connected; `vibration` (the board's scale port) drives the motor. Both
  /// must outlive this.
  BalanceScale(Clock& clock, balance::MtSicsClient& balance, supervisor::ScalePort& vibration,
               BalanceScaleSettings settings = {});
  /// The balance's stable weight (`S`), net, mg. Throws CellFault (BalanceFault) on an
  /// overload, underload, a wrong unit, a silent balance, or no stability in time.
  double settled_mass_mg() override;
  /// Tares the balance (`T`, when stable); a balance without taring (`ES`: level 0 only)
  /// is zeroed (`Z`) instead, which sets the same reference for the net weight.
  void tare() override;
  void start_vibration(double duty_0_1, Nanoseconds duration) override {
    vibration_.start_vibration(duty_0_1, duration);
  }
  void stop_vibration() override { vibration_.stop_vibration(); }

 private:
  /// Runs `step` until it does not throw not_executable, or the settle timeout runs out.
  template <typename Step>
  auto until_stable(Step&& step, const char* what);

  Clock& clock_;
  balance::MtSicsClient& balance_;
  supervisor::ScalePort& vibration_;
  BalanceScaleSettings settings_;
};

}  // namespace granular::adapters
