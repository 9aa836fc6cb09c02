#pragma once
// ScalePort over a laboratory balance that speaks MT-SICS (host/balance), for a cell whose
// file says `scale: {kind: mt-sics, ...}`. The balance weighs; the vibration motor stays on
// the end-effector board, so start/stop_vibration go to the board's ScalePort.
//
// A settled mass comes, by default (`scale.settle: estimate`), from the host's estimate on
// the balance's dynamic stream (`SIR`, StreamSettledEstimator): every reading of a fresh
// stream is fitted with the pan's free response until the resting value's standard error is
// small enough, about half the time the balance takes to call its reading stable. When the
// fit does not converge within `estimate_timeout` (the load still changing, vibration, a
// pan unlike the one identified) the balance's own stable weight (`S`) is asked for, as with
// `scale.settle: stable-flag`. The estimate is a fit of the balance's readings, never a
// value of its own: no readings, no mass.
#include <chrono>
#include <cstdint>
#include <optional>

#include "granular/balance/client.hpp"
#include "granular/balance/stream_settled_estimator.hpp"
#include "granular/common/clock.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::adapters {

/// Where a settled mass comes from.
enum class SettleSource {
  estimate,     ///< the host's fit of the dynamic stream
  stable_flag,  ///< the balance's stable weight (`S`)
};

struct BalanceScaleSettings {
  /// estimate: the stream estimate first, `S` when it does not converge; stable_flag: `S`.
  SettleSource settle = SettleSource::estimate;
  /// The estimator: the balance's SIR rate and the pan's dynamics as the balance shows them.
  balance::StreamEstimatorSettings estimator{};
  /// How long the stream estimate may take before `S` is asked (within settle_timeout).
  Nanoseconds estimate_timeout{std::chrono::seconds(4)};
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
  /// The settled net weight, mg: the stream estimate when it converges (settle: estimate),
  /// else the balance's stable weight (`S`). Throws CellFault (BalanceFault) on an overload,
  /// underload, a wrong unit, a silent balance, or no stability within settle_timeout.
  double settled_mass_mg() override;
  /// Where the last settled mass came from, and how many came from each so far.
  [[nodiscard]] SettleSource last_source() const { return last_source_; }
  [[nodiscard]] std::uint64_t estimates() const { return estimates_; }
  [[nodiscard]] std::uint64_t stable_reads() const { return stable_reads_; }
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
  auto until_stable(Step&& step, const char* what, Nanoseconds deadline);
  /// The stream estimate, or nothing when it did not converge before `deadline`.
  std::optional<double> stream_estimate(Nanoseconds deadline);

  Clock& clock_;
  balance::MtSicsClient& balance_;
  supervisor::ScalePort& vibration_;
  BalanceScaleSettings settings_;
  balance::StreamSettledEstimator estimator_;
  SettleSource last_source_ = SettleSource::stable_flag;
  std::uint64_t estimates_ = 0, stable_reads_ = 0;
};

}  // namespace granular::adapters
