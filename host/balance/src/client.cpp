#include "granular/balance/client.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

namespace granular::balance {

namespace {
using std::chrono::milliseconds;

std::string kind_text(const Response& r) {
  return r.status.empty() ? r.command : r.command + " " + r.status;
}
}  // namespace

MtSicsClient::MtSicsClient(Clock& clock, const Endpoint& endpoint, ClientSettings settings)
    : MtSicsClient(
          clock,
          [endpoint, timeout = settings.connect_timeout_ms] {
            return open_transport(endpoint, timeout);
          },
          endpoint.describe(), settings) {}

MtSicsClient::MtSicsClient(Clock& clock, Connector connector, std::string description,
                           ClientSettings settings)
    : clock_(clock),
      connector_(std::move(connector)),
      description_(std::move(description)),
      settings_(settings) {}

std::uint64_t MtSicsClient::garbled_lines() const {
  return garbled_ + lines_.overlong_lines();
}

std::optional<Response> MtSicsClient::next_response(Nanoseconds deadline) {
  for (;;) {
    while (auto line = lines_.next_line()) {
      if (auto r = parse_response(*line)) return r;
      ++garbled_;
    }
    const Nanoseconds now = clock_.now();
    if (now >= deadline) return std::nullopt;
    const auto left_ms = std::chrono::duration_cast<milliseconds>(deadline - now).count() + 1;
    // Short polls, and the clock's due activities between them: a balance's `S` may take
    // seconds, and the host's other periodic work (the board's 50 ms heartbeat on the same
    // clock) must keep running meanwhile, or the board fails safe and refuses the motor.
    lines_.feed(link_->read_some(static_cast<int>(std::min<long long>(left_ms, 2))));
    clock_.wait_for_activity(clock_.now());
  }
}

std::optional<Response> MtSicsClient::try_transact(const std::string& command,
                                                   const std::string& answer, int timeout_ms) {
  link_->write(command + "\r\n");
  const Nanoseconds deadline = clock_.now() + milliseconds(timeout_ms);
  while (auto r = next_response(deadline)) {
    if (r->command == answer || r->kind == ResponseKind::syntax_error ||
        r->kind == ResponseKind::transmission_error || r->kind == ResponseKind::logical_error)
      return r;
    ++unexpected_;
  }
  return std::nullopt;
}

void MtSicsClient::open_and_reset() {
  link_.reset();
  lines_.clear();
  link_ = connector_();
  // `@` also stops a stream that a previous session left running; stale lines before its
  // answer are skipped as unexpected.
  const auto r = try_transact("@", "I4", settings_.response_timeout_ms);
  if (!r)
    throw BalanceFault(FaultKind::silent,
                       fmt::format("{}: the balance did not answer the reset (@) within {} ms",
                                   description_, settings_.response_timeout_ms));
  if (r->kind != ResponseKind::done || r->texts.empty())
    throw BalanceFault(FaultKind::identity,
                       fmt::format("{}: the reset (@) was answered with {}, not I4 A \"serial\"",
                                   description_, kind_text(*r)));
  if (!identity_.serial.empty() && r->texts[0] != identity_.serial)
    throw BalanceFault(FaultKind::identity,
                       fmt::format("{}: another balance answered (serial {}, was {})", description_,
                                   r->texts[0], identity_.serial));
  identity_.serial = r->texts[0];
  streaming_ = false;
}

void MtSicsClient::connect() {
  identity_ = {};
  open_and_reset();
  const Response i2 = transact("I2", "I2", settings_.response_timeout_ms);
  if (i2.kind != ResponseKind::done || i2.texts.empty()) fail_on(i2, "I2");
  // I2 A "<type> <capacity> <unit>": the last two words are the capacity.
  const std::string& text = i2.texts[0];
  const auto unit_at = text.find_last_of(' ');
  const auto value_at =
      unit_at == std::string::npos ? std::string::npos : text.find_last_of(' ', unit_at - 1);
  std::optional<double> capacity_mg;
  if (value_at != std::string::npos && unit_at > value_at + 1) {
    const auto probe = parse_response("S S " + text.substr(value_at + 1, unit_at - value_at - 1) +
                                      " " + text.substr(unit_at + 1));
    if (probe) capacity_mg = to_mg(*probe->value, probe->unit);
  }
  if (!capacity_mg)
    throw BalanceFault(
        FaultKind::identity,
        fmt::format("{}: balance data (I2) '{}' has no capacity in g or mg", description_, text));
  identity_.model = text.substr(0, value_at);
  identity_.model.erase(identity_.model.find_last_not_of(' ') + 1);
  identity_.capacity_g = *capacity_mg / 1000.0;
  const Response i4 = transact("I4", "I4", settings_.response_timeout_ms);
  if (i4.kind != ResponseKind::done || i4.texts.empty()) fail_on(i4, "I4");
  identity_.serial = i4.texts[0];
}

void MtSicsClient::reconnect(const std::string& why) {
  std::string last = why;
  for (int attempt = 1; attempt <= settings_.reconnect_attempts; ++attempt) {
    fmt::print(stderr, "granular: {}; reconnecting ({} of {})\n", last, attempt,
               settings_.reconnect_attempts);
    clock_.sleep_for(milliseconds(settings_.reconnect_backoff_ms));
    try {
      const bool was_streaming = streaming_;
      open_and_reset();
      if (was_streaming) {
        link_->write("SIR\r\n");
        streaming_ = true;
      }
      ++reconnects_;
      return;
    } catch (const BalanceFault& e) {
      if (e.kind() == FaultKind::identity) throw;
      last = e.what();
    } catch (const LinkError& e) {
      last = e.what();
    }
  }
  link_.reset();
  throw BalanceFault(FaultKind::link, fmt::format("{} (gave up after {} reconnects)", last,
                                                  settings_.reconnect_attempts));
}

Response MtSicsClient::transact(const std::string& command, const std::string& answer,
                                int timeout_ms) {
  if (!link_) reconnect("not connected");
  for (int attempt = 0;; ++attempt) {
    std::string why;
    try {
      if (auto r = try_transact(command, answer, timeout_ms)) return *r;
      why = fmt::format("{}: no answer to {} within {} ms", description_, command, timeout_ms);
      if (attempt >= settings_.reconnect_attempts) throw BalanceFault(FaultKind::silent, why);
    } catch (const LinkError& e) {
      why = e.what();
      if (attempt >= settings_.reconnect_attempts) throw BalanceFault(FaultKind::link, why);
    }
    reconnect(why);
  }
}

void MtSicsClient::fail_on(const Response& r, const std::string& command) const {
  const std::string head = fmt::format("{}: {}", description_, command);
  switch (r.kind) {
    case ResponseKind::overload:
      throw BalanceFault(FaultKind::overload, head + ": overload (S +): more than the capacity");
    case ResponseKind::underload:
      throw BalanceFault(FaultKind::underload, head + ": underload (S -): is the pan in place?");
    case ResponseKind::weight_not_possible:
    case ResponseKind::not_executable:
      throw BalanceFault(
          FaultKind::not_executable,
          fmt::format("{}: not executable now ({}): no stability or busy", head, kind_text(r)));
    case ResponseKind::over_range:
    case ResponseKind::under_range:
      throw BalanceFault(FaultKind::out_of_range,
                         fmt::format("{}: out of range ({})", head, kind_text(r)));
    case ResponseKind::syntax_error:
      throw BalanceFault(FaultKind::refused, head + ": the balance does not know it (ES)");
    case ResponseKind::transmission_error:
      throw BalanceFault(FaultKind::refused, head + ": transmission error (ET)");
    case ResponseKind::logical_error:
      throw BalanceFault(FaultKind::refused, head + ": cannot be executed (EL)");
    default:
      throw BalanceFault(FaultKind::refused,
                         fmt::format("{}: unexpected answer {}", head, kind_text(r)));
  }
}

Reading MtSicsClient::to_reading(const Response& r, Nanoseconds t, const char* what) const {
  if (r.kind != ResponseKind::weight_stable && r.kind != ResponseKind::weight_dynamic)
    fail_on(r, what);
  const auto mg = to_mg(*r.value, r.unit);
  if (!mg)
    throw BalanceFault(FaultKind::wrong_unit,
                       fmt::format("{}: {}: the balance sends weights in '{}'; set its host unit "
                                   "to g or mg",
                                   description_, what, r.unit));
  return Reading{t, *mg, r.kind == ResponseKind::weight_stable};
}

Reading MtSicsClient::read_stable() {
  if (streaming_) stop_streaming();
  const Response r = transact("S", "S", settings_.stable_timeout_ms);
  return to_reading(r, clock_.now(), "S");
}

Reading MtSicsClient::read_immediate() {
  if (streaming_) stop_streaming();
  const Response r = transact("SI", "S", settings_.response_timeout_ms);
  return to_reading(r, clock_.now(), "SI");
}

void MtSicsClient::start_streaming() {
  if (!link_) reconnect("not connected");
  try {
    link_->write("SIR\r\n");
  } catch (const LinkError& e) {
    reconnect(e.what());
    link_->write("SIR\r\n");
  }
  streaming_ = true;
}

Reading MtSicsClient::next_streamed() {
  if (!streaming_) start_streaming();
  for (int attempt = 0;; ++attempt) {
    std::string why;
    try {
      const Nanoseconds deadline = clock_.now() + milliseconds(settings_.response_timeout_ms);
      while (auto r = next_response(deadline)) {
        if (r->command != "S" && r->status.empty()) fail_on(*r, "SIR");  // ES, ET, EL
        if (r->command != "S") {
          ++unexpected_;
          continue;
        }
        if (r->kind == ResponseKind::weight_not_possible) continue;  // busy (taring)
        return to_reading(*r, clock_.now(), "SIR");
      }
      why = fmt::format("{}: the stream (SIR) sent nothing for {} ms", description_,
                        settings_.response_timeout_ms);
      if (attempt >= settings_.reconnect_attempts) throw BalanceFault(FaultKind::silent, why);
    } catch (const LinkError& e) {
      why = e.what();
      if (attempt >= settings_.reconnect_attempts) throw BalanceFault(FaultKind::link, why);
    }
    reconnect(why);
  }
}

void MtSicsClient::stop_streaming() {
  streaming_ = false;
  const Response r = transact("@", "I4", settings_.response_timeout_ms);
  if (r.kind != ResponseKind::done) fail_on(r, "@");
}

void MtSicsClient::zero() {
  if (streaming_) stop_streaming();
  const Response r = transact("Z", "Z", settings_.stable_timeout_ms);
  if (r.kind != ResponseKind::done) fail_on(r, "Z");
}

double MtSicsClient::tare() {
  if (streaming_) stop_streaming();
  const Response r = transact("T", "T", settings_.stable_timeout_ms);
  if (r.kind != ResponseKind::tare_stable) fail_on(r, "T");
  const auto mg = to_mg(*r.value, r.unit);
  if (!mg)
    throw BalanceFault(FaultKind::wrong_unit,
                       fmt::format("{}: T: the balance sends weights in '{}'; set its host unit "
                                   "to g or mg",
                                   description_, r.unit));
  return *mg;
}

void MtSicsClient::clear_tare() {
  if (streaming_) stop_streaming();
  const Response r = transact("TAC", "TAC", settings_.response_timeout_ms);
  if (r.kind != ResponseKind::done) fail_on(r, "TAC");
}

}  // namespace granular::balance
