#pragma once
// A small scripted stand-in for the board, for the client's tests: runs as a 1 ms Clock
// activity, answers commands per a script, sends heartbeats and telemetry, and enforces
// the actuator-enable rule of the host heartbeat. Not the firmware: only what the tests need.
#include <chrono>
#include <cstdint>
#include <map>
#include <vector>

#include "granular/can/can_bus.hpp"
#include "granular/common/clock.hpp"
#include "granular/protocol/protocol.hpp"

namespace granular::endeffector::test {

namespace p = protocol;
using namespace std::chrono_literals;

class FakeBoard {
 public:
  FakeBoard(Clock& clock, can::CanBus& bus, std::uint8_t node_id)
      : clock_(clock), bus_(bus), node_(node_id) {
    activity_ = clock.schedule_periodic("fake board", 1ms, [this](Nanoseconds now) { step(now); });
  }
  ~FakeBoard() { clock_.cancel(activity_); }

  // ----- script
  std::uint8_t protocol_major = p::kProtocolVersionMajor;
  std::uint8_t firmware_minor = 3;
  bool silent = false;                          ///< answers nothing, sends nothing
  std::map<p::MessageKind, p::Result> results;  ///< forced Ack results by command
  std::map<p::MessageKind, bool> ignore;        ///< commands never acknowledged
  double mass_mg = 0.0;
  bool stable = false;
  p::FilterConfig filter;
  std::int32_t calibrate_gain = 0;

  // ----- observations
  std::vector<p::CanFrame> commands;  ///< every command frame received for this node
  unsigned host_heartbeats = 0;
  bool actuators_enable = false;
  Nanoseconds last_heartbeat_at{-1};
  p::NodeState state = p::NodeState::standby;
  std::uint16_t latched = 0;

  void send_emergency(p::ErrorCode code, std::uint16_t detail) {
    p::Emergency e;
    e.error_code = code;
    e.node_state = state;
    e.detail = detail;
    e.uptime_ms = uptime_ms();
    latched = static_cast<std::uint16_t>(latched | p::fault_bit(code));
    send(e);
  }

  template <typename M>
  void send(const M& m) {
    p::CanFrame f;
    if (p::encode(m, node_, f) == p::Result::ok) bus_.send(f);
  }

 private:
  std::uint32_t uptime_ms() const {
    return static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(now_).count());
  }

  void step(Nanoseconds now) {
    now_ = now;
    while (auto f = bus_.receive()) {
      if (silent) continue;
      p::ParsedId id{};
      if (p::parse_id(f->id, id) != p::Result::ok || id.node_id != node_) continue;
      if (p::descriptor(id.kind).is_command) commands.push_back(*f);
      const p::Result r = p::dispatch(*f, [&](std::uint8_t, const auto& m) { on(m); });
      if (r != p::Result::ok && p::descriptor(id.kind).is_command)
        send(p::make_ack(id.kind, f->length > 0 ? f->data[0] : 0, r));
    }
    if (silent) return;
    const bool heartbeat_live =
        last_heartbeat_at >= Nanoseconds{0} &&
        now - last_heartbeat_at <= std::chrono::milliseconds(p::kHostHeartbeatTimeoutMs) &&
        actuators_enable;
    if (state == p::NodeState::operational && !heartbeat_live) state = p::NodeState::failsafe;
    if (tick_ % 100 == 0) {
      p::BoardHeartbeat hb;
      hb.node_state = state;
      hb.actuators_enabled = heartbeat_live;
      hb.active_faults = 0;
      hb.uptime_ms = uptime_ms();
      send(hb);
    }
    if (tick_ % filter.telemetry_period_ms == 0) {
      p::ScaleTelemetry t;
      t.mass_ug = static_cast<std::int32_t>(mass_mg * 1000.0);
      t.stable = stable;
      t.sequence = telemetry_sequence_++;
      t.timestamp_ms = static_cast<std::uint16_t>(uptime_ms());
      send(t);
      p::ScaleSettled s;
      s.settled_mass_ug = t.mass_ug;
      s.confidence_pct = stable ? 95 : 40;
      s.valid = true;
      s.converged = stable;
      s.timestamp_ms = t.timestamp_ms;
      send(s);
    }
    ++tick_;
  }

  void ack(p::MessageKind kind, std::uint8_t sequence, std::int32_t detail = 0) {
    if (ignore.count(kind) != 0) return;
    const auto it = results.find(kind);
    send(p::make_ack(kind, sequence, it == results.end() ? p::Result::ok : it->second, detail));
  }

  void on(const p::HostHeartbeat& hb) {
    ++host_heartbeats;
    last_heartbeat_at = now_;
    actuators_enable = hb.actuators_enable;
    if (actuators_enable && state != p::NodeState::fault) state = p::NodeState::operational;
  }
  void on(const p::IdentityRequest& m) {
    if (ignore.count(p::MessageKind::identity_request) != 0) return;
    p::Identity id;
    id.sequence = m.sequence;
    id.firmware_major = 0;
    id.firmware_minor = firmware_minor;
    id.firmware_patch = 7;
    id.protocol_major = protocol_major;
    id.protocol_minor = 4;
    id.board_kind = p::BoardKind::simulated;
    id.board_serial = 321;
    send(id);
    ack(p::MessageKind::identity_request, m.sequence);
  }
  void on(const p::FilterConfigGet& m) {
    filter.sequence = m.sequence;
    send(filter);
    ack(p::MessageKind::filter_config_get, m.sequence);
  }
  void on(const p::FilterConfigSet& m) {
    filter.window_samples = m.window_samples;
    filter.stable_band_ug = m.stable_band_ug;
    filter.stable_hold_ms = m.stable_hold_ms;
    filter.telemetry_period_ms = m.telemetry_period_ms;
    filter.sequence = m.sequence;
    send(filter);
    ack(p::MessageKind::filter_config_set, m.sequence);
  }
  void on(const p::FaultStatusRequest& m) {
    p::FaultStatus s;
    s.sequence = m.sequence;
    s.latched_faults = latched;
    s.heartbeat_timeouts = 2;
    send(s);
    ack(p::MessageKind::fault_status_request, m.sequence);
  }
  void on(const p::ClearFaults& m) {
    latched = static_cast<std::uint16_t>(latched & ~m.mask);
    ack(p::MessageKind::clear_faults, m.sequence);
  }
  void on(const p::Calibrate& m) {
    ack(p::MessageKind::calibrate, m.sequence, m.point == 2 ? calibrate_gain : 0);
  }
  void on(const p::RawSamplesRequest& m) {
    ack(p::MessageKind::raw_samples_request, m.sequence);
    p::RawSamplesHeader h;
    h.timestamp_us = uptime_ms() * 1000U;
    h.sample_count = m.sample_count;
    h.interval_us = 1000;
    send(h);
    for (std::uint16_t i = 0; i < m.sample_count; i = static_cast<std::uint16_t>(i + 2)) {
      p::RawSamplesData d;
      d.index = i;
      d.sample_a = -1000 * i;
      d.sample_b = i + 1 < m.sample_count ? -1000 * (i + 1) : 0;
      send(d);
    }
  }
  template <p::MessageKind K>
  void on(const p::SequenceOnlyCommand<K>& m) {
    ack(K, m.sequence);
  }
  template <typename M>
  void on(const M& m) {
    if constexpr (p::descriptor(M::kKind).is_command) {
      const bool actuator = M::kKind == p::MessageKind::vibrate_pulse_train ||
                            M::kKind == p::MessageKind::vibrate_tap ||
                            M::kKind == p::MessageKind::vibrate_continuous;
      if (actuator && state != p::NodeState::operational) {
        send(p::make_ack(M::kKind, m.sequence, p::Result::actuators_disabled));
        return;
      }
      ack(M::kKind, m.sequence);
    }
  }

  Clock& clock_;
  can::CanBus& bus_;
  std::uint8_t node_;
  Clock::ActivityId activity_;
  Nanoseconds now_{0};
  std::uint64_t tick_ = 0;
  std::uint8_t telemetry_sequence_ = 0;
};

}  // namespace granular::endeffector::test
