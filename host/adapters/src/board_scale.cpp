#include "granular/adapters/board_scale.hpp"

#include <fmt/format.h>

#include "granular/common/errors.hpp"

namespace granular::adapters {

namespace {
void require(const endeffector::CommandResult& r, const char* what) {
  if (!r.ok()) throw CellFault(fmt::format("{}: {}", what, r.message));
}

/// A failure the link caused, not the board's judgement: the frame or its Ack was lost, the
/// bus refused it for a moment, or it arrived damaged (the board saw a wrong length or an
/// unknown identifier, which the host never sends on purpose).
bool transient(const endeffector::CommandResult& r) {
  using endeffector::CommandStatus;
  if (r.status == CommandStatus::timeout || r.status == CommandStatus::send_failed) return true;
  return r.status == CommandStatus::rejected && (r.board_result == protocol::Result::wrong_length ||
                                                 r.board_result == protocol::Result::unknown_id);
}
}  // namespace

template <typename Send>
endeffector::CommandResult BoardScale::with_retries(Send&& send) {
  for (int attempt = 0;; ++attempt) {
    endeffector::CommandResult r = send();
    if (r.ok() || !transient(r) || attempt >= settings_.command_retries) return r;
    ++transient_retries_;
    clock_.sleep_for(settings_.retry_backoff);
  }
}

BoardScale::BoardScale(Clock& clock, EndEffectorClient& client, BoardScaleSettings settings)
    : clock_(clock), client_(client), settings_(settings) {
  endeffector::FilterSettings f;
  f.window_samples = settings_.window_samples;
  f.stable_band_mg = settings_.stable_band_mg;
  f.stable_hold_ms = settings_.stable_hold_ms;
  f.telemetry_period_ms = 20;
  // Re-sent like every command when the link loses or damages it (a lost frame at start-up
  // otherwise failed the whole connection).
  require(with_retries([&] { return client_.set_filter_config(f).result; }),
          "configuring the scale filter");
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

void BoardScale::tare() {
  require(with_retries([&] { return client_.tare(); }), "tare");
}

void BoardScale::start_vibration(double duty_0_1, Nanoseconds duration) {
  // A start whose Ack was lost (timeout) may have started the motor: the re-sent start then
  // finds the board running that command and answers busy. So a busy answer after a lost
  // Ack stops the motor first and starts again (the duration counts from the new start).
  bool maybe_running = false;
  int transient_attempts = 0, busy_attempts = 0;
  for (;;) {
    const endeffector::CommandResult r = client_.vibrate_continuous(duty_0_1, duration);
    if (r.ok()) return;
    if (transient(r) && transient_attempts < settings_.command_retries) {
      ++transient_attempts;
      ++transient_retries_;
      if (r.status == endeffector::CommandStatus::timeout) maybe_running = true;
      clock_.sleep_for(settings_.retry_backoff);
      continue;
    }
    const bool busy = r.status == endeffector::CommandStatus::rejected &&
                      r.board_result == protocol::Result::busy;
    if (busy && maybe_running) {
      stop_vibration();
      maybe_running = false;
      continue;
    }
    if (busy && busy_attempts < 20) {
      ++busy_attempts;
      clock_.sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    require(r, "starting the vibration motor");
    return;
  }
}

void BoardScale::stop_vibration() {
  require(with_retries([&] { return client_.stop_vibration(); }), "stopping the vibration motor");
}

}  // namespace granular::adapters
