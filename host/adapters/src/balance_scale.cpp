#include "granular/adapters/balance_scale.hpp"

#include <fmt/format.h>

namespace granular::adapters {

BalanceScale::BalanceScale(Clock& clock, balance::MtSicsClient& balance,
                           supervisor::ScalePort& vibration, BalanceScaleSettings settings)
    : clock_(clock), balance_(balance), vibration_(vibration), settings_(settings) {}

template <typename Step>
auto BalanceScale::until_stable(Step&& step, const char* what) {
  const Nanoseconds deadline = clock_.now() + settings_.settle_timeout;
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

double BalanceScale::settled_mass_mg() {
  return until_stable([&] { return balance_.read_stable().mass_mg; }, "settled mass");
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
      "tare");
}

}  // namespace granular::adapters
