#include "granular/supervisor/adapters/board_scale.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

namespace {
void require(const endeffector::CommandResult& r, const char* what) {
  if (!r.ok()) throw CellFault(fmt::format("{}: {}", what, r.message));
}
}  // namespace

BoardScale::BoardScale(Clock& clock, EndEffectorClient& client, BoardScaleSettings settings)
    : clock_(clock), client_(client), settings_(settings) {
  endeffector::FilterSettings f;
  f.window_samples = settings_.window_samples;
  f.stable_band_mg = settings_.stable_band_mg;
  f.stable_hold_ms = settings_.stable_hold_ms;
  f.telemetry_period_ms = 20;
  require(client_.set_filter_config(f).result, "configuring the scale filter");
  client_.set_actuators_enabled(true);
}

double BoardScale::settled_mass_mg() {
  const auto t = client_.wait_for_stable(settings_.settle_timeout);
  if (!t)
    throw CellFault(fmt::format("the scale did not settle within {:.0f} s",
                                std::chrono::duration<double>(settings_.settle_timeout).count()));
  if (t->overload) throw CellFault("the scale reports an overload");
  if (t->adc_fault) throw CellFault("the scale reports an ADC fault");
  return t->mass_mg;
}

void BoardScale::tare() { require(client_.tare(), "tare"); }

void BoardScale::start_vibration(double duty_0_1, Nanoseconds duration) {
  for (int attempt = 0;; ++attempt) {
    const endeffector::CommandResult r = client_.vibrate_continuous(duty_0_1, duration);
    if (r.status == endeffector::CommandStatus::rejected && r.board_result == protocol::Result::busy && attempt < 20) {
      clock_.sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    require(r, "starting the vibration motor");
    return;
  }
}

void BoardScale::stop_vibration() { require(client_.stop_vibration(), "stopping the vibration motor"); }

}  // namespace granular::supervisor
