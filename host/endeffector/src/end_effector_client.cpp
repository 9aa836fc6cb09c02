#include "granular/endeffector/end_effector_client.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granular/common/errors.hpp"

namespace granular::endeffector {

using namespace std::chrono_literals;
namespace p = protocol;

const char* to_string(CommandStatus s) {
  switch (s) {
    case CommandStatus::ok:
      return "ok";
    case CommandStatus::rejected:
      return "rejected";
    case CommandStatus::timeout:
      return "timeout";
    case CommandStatus::send_failed:
      return "send_failed";
  }
  return "unknown";
}

std::string FaultReport::describe() const {
  return std::string("board fault ") + p::to_string(code) + " (detail " + std::to_string(detail) +
         ", board now " + p::to_string(node_state) + ", at board uptime " +
         std::to_string(board_uptime_ms) + " ms)";
}

namespace {

/// Rounds `value * scale` to an integer in [lo, hi]; throws naming the parameter otherwise.
std::int64_t to_steps(double value, double scale, std::int64_t lo, std::int64_t hi,
                      const char* parameter, const char* range) {
  if (!std::isfinite(value))
    throw std::invalid_argument(std::string(parameter) + " must be a finite number in " + range);
  const double steps = std::round(value * scale);
  if (steps < static_cast<double>(lo) || steps > static_cast<double>(hi))
    throw std::invalid_argument(std::string(parameter) + " = " + std::to_string(value) +
                                " is outside " + range);
  return static_cast<std::int64_t>(steps);
}

std::uint8_t duty_pct(double duty_0_1, const char* parameter) {
  return static_cast<std::uint8_t>(to_steps(duty_0_1, 100.0, 1, 100, parameter, "[0.01, 1]"));
}

FilterSettings from_message(const p::FilterConfig& m) {
  FilterSettings s;
  s.window_samples = m.window_samples;
  s.stable_band_mg = m.stable_band_ug / 1000.0;
  s.stable_hold_ms = m.stable_hold_ms;
  s.telemetry_period_ms = m.telemetry_period_ms;
  return s;
}

long long to_ms(Nanoseconds d) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
}

}  // namespace

EndEffectorClient::EndEffectorClient(Clock& clock, can::CanBus& bus, std::uint8_t node_id,
                                     ClientTimeouts timeouts)
    : clock_(clock), bus_(bus), node_id_(node_id), timeouts_(timeouts) {
  if (node_id > p::kMaxNodeId)
    throw std::invalid_argument("EndEffectorClient: node id " + std::to_string(node_id) +
                                " is outside 0..15");
}

EndEffectorClient::~EndEffectorClient() {
  stop_heartbeat();
}

std::string EndEffectorClient::who() const {
  return "end-effector node " + std::to_string(node_id_) + " on " + bus_.name();
}

// ---------------------------------------------------------------- heartbeat

void EndEffectorClient::start_heartbeat() {
  if (heartbeat_) return;
  send_heartbeat(clock_.now());
  heartbeat_ = clock_.schedule_periodic(
      "endeffector heartbeat node " + std::to_string(node_id_), timeouts_.heartbeat_period,
      [this](Nanoseconds now) {
        send_heartbeat(now);
        poll();
      },
      timeouts_.heartbeat_period);
}

void EndEffectorClient::stop_heartbeat() {
  if (!heartbeat_) return;
  clock_.cancel(*heartbeat_);
  heartbeat_.reset();
}

void EndEffectorClient::send_heartbeat(Nanoseconds now) {
  p::HostHeartbeat hb;
  hb.host_state = host_state_;
  hb.actuators_enable = actuators_enable_;
  hb.uptime_ms = static_cast<std::uint32_t>(to_ms(now) & 0xFFFFFFFFLL);
  p::CanFrame f;
  if (p::encode(hb, node_id_, f) == p::Result::ok) (void)send_frame(f);
}

void EndEffectorClient::set_actuators_enabled(bool enabled) {
  if (enabled == actuators_enable_) return;
  actuators_enable_ = enabled;
  if (heartbeat_) send_heartbeat(clock_.now());
}

void EndEffectorClient::set_host_state(p::HostState state) {
  if (state == host_state_) return;
  host_state_ = state;
  if (heartbeat_) send_heartbeat(clock_.now());
}

bool EndEffectorClient::send_frame(const p::CanFrame& frame) {
  return bus_.send(frame);
}

// ---------------------------------------------------------------- receiving

void EndEffectorClient::poll() {
  while (auto frame = bus_.receive()) handle(*frame);
}

void EndEffectorClient::handle(const p::CanFrame& frame) {
  p::ParsedId id{};
  if (p::parse_id(frame.id, id) != p::Result::ok) return;  // not our protocol
  if (id.node_id != node_id_) return;                      // another board
  if (p::descriptor(id.kind).direction != p::Direction::board_to_host) return;
  const Nanoseconds now = clock_.now();
  const p::Result r = p::dispatch(frame, [&](std::uint8_t, const auto& m) {
    using M = std::remove_cvref_t<decltype(m)>;
    if constexpr (std::is_same_v<M, p::ScaleTelemetry>) {
      Telemetry t;
      t.mass_mg = m.mass_ug / 1000.0;
      t.stable = m.stable;
      t.overload = m.overload;
      t.adc_fault = m.adc_fault;
      t.tared = m.tared;
      t.sequence = m.sequence;
      t.board_time_ms = m.timestamp_ms;
      t.received_at = now;
      if (telemetry_)
        telemetry_lost_ += static_cast<std::uint8_t>(m.sequence - telemetry_->sequence - 1U);
      telemetry_ = t;
      ++telemetry_count_;
      if (telemetry_listener_) telemetry_listener_(t);
    } else if constexpr (std::is_same_v<M, p::ScaleSettled>) {
      SettledEstimate s;
      s.settled_mass_mg = m.settled_mass_ug / 1000.0;
      s.confidence_pct = m.confidence_pct;
      s.valid = m.valid;
      s.converged = m.converged;
      s.board_time_ms = m.timestamp_ms;
      s.received_at = now;
      settled_ = s;
    } else if constexpr (std::is_same_v<M, p::BoardHeartbeat>) {
      BoardStatus b;
      b.node_state = m.node_state;
      b.actuators_enabled = m.actuators_enabled;
      b.vibrating = m.vibrating;
      b.calibrated = m.calibrated;
      b.active_faults = m.active_faults;
      b.uptime_ms = m.uptime_ms;
      b.received_at = now;
      board_status_ = b;
    } else if constexpr (std::is_same_v<M, p::Emergency>) {
      FaultReport f;
      f.code = m.error_code;
      f.node_state = m.node_state;
      f.detail = m.detail;
      f.board_uptime_ms = m.uptime_ms;
      f.received_at = now;
      if (faults_.size() < 1000) faults_.push_back(f);
      if (fault_listener_) fault_listener_(f);
    } else if constexpr (std::is_same_v<M, p::Ack>) {
      if (acks_.size() >= 64) acks_.erase(acks_.begin());
      acks_.push_back(m);
    } else if constexpr (std::is_same_v<M, p::Identity>) {
      identity_reply_ = m;
    } else if constexpr (std::is_same_v<M, p::FilterConfig>) {
      filter_reply_ = m;
    } else if constexpr (std::is_same_v<M, p::FaultStatus>) {
      fault_reply_ = m;
    } else if constexpr (std::is_same_v<M, p::CalibrationInfo>) {
      calibration_reply_ = m;
    } else if constexpr (std::is_same_v<M, p::RawSamplesHeader>) {
      raw_header_ = m;
      raw_counts_.assign(m.sample_count, 0);
      raw_have_.assign(m.sample_count, false);
      raw_received_ = 0;
    } else if constexpr (std::is_same_v<M, p::RawSamplesData>) {
      if (!raw_header_) return;
      for (std::size_t k = 0; k < 2; ++k) {
        const std::size_t index = m.index + k;
        if (index >= raw_counts_.size() || raw_have_[index]) continue;
        raw_counts_[index] = k == 0 ? m.sample_a : m.sample_b;
        raw_have_[index] = true;
        ++raw_received_;
      }
    }
  });
  if (r != p::Result::ok) ++malformed_;
}

// ---------------------------------------------------------------- commands

template <typename M>
CommandResult EndEffectorClient::command(const M& message, Nanoseconds timeout,
                                         const std::function<bool()>& answered) {
  const p::MessageDescriptor& d = p::descriptor(M::kKind);
  CommandResult result;
  p::CanFrame frame;
  if (p::encode(message, node_id_, frame) != p::Result::ok)
    throw std::invalid_argument(std::string(d.name) +
                                ": a parameter is outside its protocol range (shared/PROTOCOL.md)");
  poll();
  if (!send_frame(frame)) {
    result.status = CommandStatus::send_failed;
    result.message = std::string(d.name) + " to " + who() + ": the bus refused the frame (" +
                     can::to_string(bus_.status().state) + ": " + bus_.status().last_error + ")";
    return result;
  }
  const Nanoseconds deadline = clock_.now() + timeout;
  for (;;) {
    poll();
    const auto it = std::find_if(acks_.begin(), acks_.end(), [&](const p::Ack& a) {
      return a.command == d.function_code && a.sequence == message.sequence;
    });
    if (it != acks_.end()) {
      const p::Ack ack = *it;
      acks_.erase(it);
      result.board_result = ack.result;
      result.detail = ack.detail;
      if (ack.result != p::Result::ok) {
        result.status = CommandStatus::rejected;
        result.message =
            std::string(d.name) + " refused by " + who() + ": " + p::to_string(ack.result);
        return result;
      }
      if (!answered || answered()) {
        result.status = CommandStatus::ok;
        result.message = std::string(d.name) + " to " + who() + ": ok";
        return result;
      }
      result.status = CommandStatus::timeout;
      result.message =
          std::string(d.name) + " to " + who() + ": acknowledged but its report is missing";
      return result;
    }
    if (clock_.now() >= deadline) break;
    clock_.wait_for_activity(deadline);
  }
  result.status = CommandStatus::timeout;
  result.message = std::string(d.name) + " to " + who() + ": no acknowledgement within " +
                   std::to_string(to_ms(timeout)) + " ms";
  return result;
}

BoardIdentity EndEffectorClient::connect() {
  start_heartbeat();
  p::IdentityRequest request;
  request.sequence = next_sequence();
  identity_reply_.reset();
  const CommandResult r = command(request, timeouts_.ack, [&] {
    return identity_reply_ && identity_reply_->sequence == request.sequence;
  });
  if (!r.ok()) throw CellFault("cannot connect to " + who() + ": " + r.message);
  const p::Identity& m = *identity_reply_;
  BoardIdentity id;
  id.firmware_major = m.firmware_major;
  id.firmware_minor = m.firmware_minor;
  id.firmware_patch = m.firmware_patch;
  id.protocol_major = m.protocol_major;
  id.protocol_minor = m.protocol_minor;
  id.board_kind = m.board_kind;
  id.board_serial = m.board_serial;
  identity_ = id;
  if (m.protocol_major != p::kProtocolVersionMajor) {
    stop_heartbeat();
    connected_ = false;
    throw CellFault(who() + " speaks CAN protocol " + std::to_string(m.protocol_major) + "." +
                    std::to_string(m.protocol_minor) + ", this host speaks " +
                    std::to_string(p::kProtocolVersionMajor) + "." +
                    std::to_string(p::kProtocolVersionMinor) +
                    ": refusing a different major version (update the firmware or the host)");
  }
  const auto version = [](unsigned a, unsigned b, unsigned c) { return (a << 16) | (b << 8) | c; };
  if (version(m.firmware_major, m.firmware_minor, m.firmware_patch) <
      version(kMinimumFirmwareMajor, kMinimumFirmwareMinor, kMinimumFirmwarePatch)) {
    stop_heartbeat();
    connected_ = false;
    throw CellFault(fmt::format(
        "{} runs firmware {}.{}.{}, older than {}.{}.{}, the minimum this host needs (the "
        "calibration page over CAN): flash the board's firmware (docs/board.md: cmake --build "
        "--preset firmware --target flash)",
        who(), m.firmware_major, m.firmware_minor, m.firmware_patch, kMinimumFirmwareMajor,
        kMinimumFirmwareMinor, kMinimumFirmwarePatch));
  }
  connected_ = true;
  return id;
}

CommandResult EndEffectorClient::tare() {
  p::Tare m;
  m.sequence = next_sequence();
  return command(m, timeouts_.settling_ack);
}

CommandResult EndEffectorClient::zero() {
  p::Zero m;
  m.sequence = next_sequence();
  return command(m, timeouts_.settling_ack);
}

CommandResult EndEffectorClient::calibrate_point(unsigned point, double reference_mass_mg) {
  if (point != 1 && point != 2)
    throw std::invalid_argument("calibrate_point: point must be 1 or 2, got " +
                                std::to_string(point));
  p::Calibrate m;
  m.sequence = next_sequence();
  m.point = static_cast<std::uint8_t>(point);
  m.reference_mass_ug = static_cast<std::int32_t>(to_steps(
      reference_mass_mg, 1000.0, 0, p::kMaxReferenceMass_ug, "reference_mass_mg", "[0, 1e6] mg"));
  return command(m, timeouts_.settling_ack);
}

CommandResult EndEffectorClient::set_pan_dynamics(double natural_hz, double damping) {
  p::PanDynamicsSet m;
  m.sequence = next_sequence();
  m.pan_natural_centihz = static_cast<std::uint16_t>(
      to_steps(natural_hz, 100.0, p::kMinPanNaturalCentiHz, p::kMaxPanNaturalCentiHz,
               "pan natural frequency", "[0.1, 50] Hz"));
  m.pan_damping_permille = static_cast<std::uint16_t>(
      to_steps(damping, 1000.0, p::kMinPanDampingPermille, p::kMaxPanDampingPermille, "pan damping",
               "[0.02, 0.95]"));
  return command(m, timeouts_.ack);
}

CommandResult EndEffectorClient::set_calibration_date(unsigned days_since_1970) {
  p::CalibrationDateSet m;
  m.sequence = next_sequence();
  m.calibration_date_days =
      static_cast<std::uint16_t>(to_steps(static_cast<double>(days_since_1970), 1.0, 1, 0xFFFF,
                                          "calibration date", "1..65535 days since 1970-01-01"));
  return command(m, timeouts_.ack);
}

Reply<CalibrationInfo> EndEffectorClient::calibration_info() {
  p::CalibrationInfoRequest m;
  m.sequence = next_sequence();
  calibration_reply_.reset();
  Reply<CalibrationInfo> reply;
  reply.result = command(m, timeouts_.ack, [&] {
    return calibration_reply_ && calibration_reply_->sequence == m.sequence;
  });
  if (reply.ok()) {
    reply.value.calibrated = calibration_reply_->calibrated;
    reply.value.calibration_date_days = calibration_reply_->calibration_date_days;
    reply.value.pan_natural_hz = calibration_reply_->pan_natural_centihz / 100.0;
    reply.value.pan_damping = calibration_reply_->pan_damping_permille / 1000.0;
  }
  return reply;
}

Reply<FilterSettings> EndEffectorClient::get_filter_config() {
  p::FilterConfigGet m;
  m.sequence = next_sequence();
  filter_reply_.reset();
  Reply<FilterSettings> reply;
  reply.result = command(m, timeouts_.ack,
                         [&] { return filter_reply_ && filter_reply_->sequence == m.sequence; });
  if (reply.ok()) reply.value = from_message(*filter_reply_);
  return reply;
}

Reply<FilterSettings> EndEffectorClient::set_filter_config(const FilterSettings& s) {
  p::FilterConfigSet m;
  m.sequence = next_sequence();
  m.window_samples = static_cast<std::uint16_t>(
      to_steps(s.window_samples, 1.0, 1, p::kMaxFilterWindowSamples, "window_samples", "1..1000"));
  m.stable_band_ug = static_cast<std::uint16_t>(
      to_steps(s.stable_band_mg, 1000.0, 1, 0xFFFF, "stable_band_mg", "[0.001, 65.535] mg"));
  m.stable_hold_ms = s.stable_hold_ms;
  m.telemetry_period_ms = static_cast<std::uint8_t>(
      to_steps(s.telemetry_period_ms, 1.0, p::kMinTelemetryPeriodMs, p::kMaxTelemetryPeriodMs,
               "telemetry_period_ms", "5..250 ms"));
  filter_reply_.reset();
  Reply<FilterSettings> reply;
  reply.result = command(m, timeouts_.ack,
                         [&] { return filter_reply_ && filter_reply_->sequence == m.sequence; });
  if (reply.ok()) reply.value = from_message(*filter_reply_);
  return reply;
}

Reply<RawSampleBatch> EndEffectorClient::request_raw_samples(unsigned sample_count) {
  p::RawSamplesRequest m;
  m.sequence = next_sequence();
  m.sample_count = static_cast<std::uint16_t>(
      to_steps(sample_count, 1.0, 1, p::kMaxRawSamples, "sample_count", "1..1024"));
  raw_header_.reset();
  raw_counts_.clear();
  raw_have_.clear();
  raw_received_ = 0;
  Reply<RawSampleBatch> reply;
  reply.result = command(m, timeouts_.ack);
  if (!reply.ok()) return reply;
  // The batch follows the Ack once the samples are taken (1 kHz).
  const Nanoseconds deadline =
      clock_.now() + std::chrono::milliseconds(sample_count) + timeouts_.ack + 1s;
  for (;;) {
    poll();
    if (raw_header_ && raw_header_->sample_count == sample_count && raw_received_ == sample_count) {
      reply.value.board_time_us = raw_header_->timestamp_us;
      reply.value.interval_us = raw_header_->interval_us;
      reply.value.counts = raw_counts_;
      return reply;
    }
    if (clock_.now() >= deadline) break;
    clock_.wait_for_activity(deadline);
  }
  reply.result.status = CommandStatus::timeout;
  reply.result.message = "RawSamplesRequest to " + who() + ": batch incomplete (" +
                         std::to_string(raw_received_) + " of " + std::to_string(sample_count) +
                         " samples)";
  return reply;
}

CommandResult EndEffectorClient::vibrate_pulse_train(const PulseTrain& t) {
  p::VibratePulseTrain m;
  m.sequence = next_sequence();
  m.duty_pct = duty_pct(t.duty_0_1, "duty_0_1");
  m.on_time_100us = static_cast<std::uint16_t>(
      to_steps(t.on_time_ms, 10.0, 1, 0xFFFF, "on_time_ms", "[0.1, 6553.5] ms"));
  m.off_time_100us = static_cast<std::uint16_t>(
      to_steps(t.off_time_ms, 10.0, 0, 0xFFFF, "off_time_ms", "[0, 6553.5] ms"));
  m.count = static_cast<std::uint16_t>(to_steps(t.count, 1.0, 1, 0xFFFF, "count", "1..65535"));
  return command(m, timeouts_.ack);
}

CommandResult EndEffectorClient::vibrate_tap(const TapPattern& t) {
  p::VibrateTap m;
  m.sequence = next_sequence();
  m.duty_pct = duty_pct(t.duty_0_1, "duty_0_1");
  m.tap_count =
      static_cast<std::uint8_t>(to_steps(t.tap_count, 1.0, 1, 255, "tap_count", "1..255"));
  m.tap_on_100us = static_cast<std::uint16_t>(
      to_steps(t.tap_on_ms, 10.0, 1, 0xFFFF, "tap_on_ms", "[0.1, 6553.5] ms"));
  m.tap_period_ms = static_cast<std::uint16_t>(
      to_steps(t.tap_period_ms, 1.0, 1, 0xFFFF, "tap_period_ms", "1..65535 ms"));
  if (m.tap_period_ms * 10.0 <= m.tap_on_100us)
    throw std::invalid_argument("tap_period_ms must exceed tap_on_ms");
  m.decay_pct =
      static_cast<std::uint8_t>(to_steps(t.decay_0_1, 100.0, 0, 100, "decay_0_1", "[0, 1]"));
  return command(m, timeouts_.ack);
}

CommandResult EndEffectorClient::vibrate_continuous(double duty_0_1, Nanoseconds timeout) {
  p::VibrateContinuous m;
  m.sequence = next_sequence();
  m.duty_pct = duty_pct(duty_0_1, "duty_0_1");
  const auto timeout_ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count();
  if (timeout_ms < 1 || timeout_ms > p::kMaxContinuousTimeoutMs)
    throw std::invalid_argument("vibrate_continuous: timeout must be 1 ms..60 s, got " +
                                std::to_string(timeout_ms) + " ms");
  m.timeout_ms = static_cast<std::uint16_t>(timeout_ms);
  return command(m, timeouts_.ack);
}

CommandResult EndEffectorClient::stop_vibration() {
  p::VibrateStop m;
  m.sequence = next_sequence();
  return command(m, timeouts_.ack);
}

Reply<FaultCounters> EndEffectorClient::fault_status() {
  p::FaultStatusRequest m;
  m.sequence = next_sequence();
  fault_reply_.reset();
  Reply<FaultCounters> reply;
  reply.result = command(m, timeouts_.ack,
                         [&] { return fault_reply_ && fault_reply_->sequence == m.sequence; });
  if (reply.ok()) {
    reply.value.active_faults = fault_reply_->active_faults;
    reply.value.latched_faults = fault_reply_->latched_faults;
    reply.value.heartbeat_timeouts = fault_reply_->heartbeat_timeouts;
    reply.value.adc_faults = fault_reply_->adc_faults;
    reply.value.can_errors = fault_reply_->can_errors;
  }
  return reply;
}

CommandResult EndEffectorClient::clear_faults(std::uint16_t mask) {
  if (mask == 0 || (mask & ~p::kAllFaultBits) != 0)
    throw std::invalid_argument("clear_faults: mask must be a non-empty subset of the fault bits");
  p::ClearFaults m;
  m.sequence = next_sequence();
  m.mask = mask;
  return command(m, timeouts_.ack);
}

std::vector<FaultReport> EndEffectorClient::take_faults() {
  poll();
  std::vector<FaultReport> out;
  out.swap(faults_);
  return out;
}

// ---------------------------------------------------------------- state

std::optional<Telemetry> EndEffectorClient::latest_telemetry() {
  poll();
  return telemetry_;
}

std::optional<SettledEstimate> EndEffectorClient::latest_settled() {
  poll();
  return settled_;
}

std::optional<BoardStatus> EndEffectorClient::board_status() {
  poll();
  return board_status_;
}

bool EndEffectorClient::board_alive() {
  poll();
  return board_status_ && clock_.now() - board_status_->received_at <= timeouts_.board_lost;
}

std::optional<Telemetry> EndEffectorClient::wait_for_telemetry(Nanoseconds timeout) {
  poll();
  const std::uint64_t seen = telemetry_count_;
  const Nanoseconds deadline = clock_.now() + timeout;
  for (;;) {
    poll();
    if (telemetry_count_ != seen) return telemetry_;
    if (clock_.now() >= deadline) return std::nullopt;
    clock_.wait_for_activity(deadline);
  }
}

std::optional<Telemetry> EndEffectorClient::wait_for_stable(Nanoseconds timeout) {
  const Nanoseconds deadline = clock_.now() + timeout;
  for (;;) {
    const Nanoseconds left = deadline - clock_.now();
    if (left <= Nanoseconds{0}) return std::nullopt;
    auto t = wait_for_telemetry(left);
    if (!t) return std::nullopt;
    if (t->stable) return t;
  }
}

}  // namespace granular::endeffector
