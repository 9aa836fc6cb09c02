#include "granular/adapters/balance_scale.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace granular::adapters {

BalanceScale::BalanceScale(Clock& clock, balance::MtSicsClient& balance,
                           supervisor::ScalePort& vibration, BalanceScaleSettings settings)
    : clock_(clock),
      balance_(balance),
      vibration_(vibration),
      settings_(settings),
      estimator_(settings.estimator) {}

template <typename Step>
auto BalanceScale::until_stable(Step&& step, const char* what, Nanoseconds deadline) {
  for (;;) {
    try {
      return step();
    } catch (const balance::BalanceFault& e) {
      if (e.kind() != balance::FaultKind::not_executable) throw;
      if (clock_.now() + settings_.retry_pause >= deadline)
        throw balance::BalanceFault(
            balance::FaultKind::not_executable,
            fmt::format("{}: the balance did not settle within {:.0f} s ({})", what,
                        std::chrono::duration<double>(settings_.settle_timeout).count(), e.what()));
      clock_.sleep_for(settings_.retry_pause);
    }
  }
}

std::optional<double> BalanceScale::stream_estimate(Nanoseconds deadline) {
  // A fresh fit on a fresh stream: every reading it uses arrived after this call.
  estimator_.restart();
  balance_.start_streaming();
  std::optional<double> mass_mg;
  try {
    while (clock_.now() < deadline) {
      estimator_.add(balance_.next_streamed().mass_mg);
      if (estimator_.valid()) {
        mass_mg = estimator_.estimate_mg();
        break;
      }
    }
  } catch (...) {
    try {
      balance_.stop_streaming();
    } catch (...) {  // the first fault is the one to report
    }
    throw;
  }
  balance_.stop_streaming();
  return mass_mg;
}

double BalanceScale::settled_mass_mg() {
  const Nanoseconds deadline = clock_.now() + settings_.settle_timeout;
  if (settings_.settle == SettleSource::estimate) {
    if (const auto m =
            stream_estimate(std::min(deadline, clock_.now() + settings_.estimate_timeout))) {
      last_source_ = SettleSource::estimate;
      ++estimates_;
      return *m;
    }
  }
  const double m =
      until_stable([&] { return balance_.read_stable().mass_mg; }, "settled mass", deadline);
  last_source_ = SettleSource::stable_flag;
  ++stable_reads_;
  return m;
}

void BalanceScale::tare() {
  until_stable(
      [&] {
        try {
          (void)balance_.tare();
        } catch (const balance::BalanceFault& e) {
          if (e.kind() != balance::FaultKind::refused) throw;
          balance_.zero();  // a level-0 balance: no T, but Z sets the same reference
        }
      },
      "tare", clock_.now() + settings_.settle_timeout);
}

}  // namespace granular::adapters
