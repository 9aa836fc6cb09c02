#include "granular/supervisor/adapters/board_scale.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::supervisor {

namespace {
void require(const endeffector::CommandResult& r, const char* what) {
  if (!r.ok()) throw CellFault(fmt::format("{}: {}", what, r.message));
}
}  // namespace

BoardScale::BoardScale(EndEffectorClient& client, BoardScaleSettings settings)
    : client_(client), settings_(settings) {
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
  require(client_.vibrate_continuous(duty_0_1, duration), "starting the vibration motor");
}

void BoardScale::stop_vibration() { require(client_.stop_vibration(), "stopping the vibration motor"); }

}  // namespace granular::supervisor
