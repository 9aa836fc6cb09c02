#include "granular/firmware/can_node.hpp"

#include <cmath>

#include "granular/protocol/codec.hpp"
#include "granular/protocol/version.hpp"

namespace granular::firmware {
namespace {
constexpr std::uint64_t kNever = 0xFFFFFFFFFFFFFFFFULL;
namespace p = protocol;

std::int32_t to_ug(float mg) {
  const double ug = static_cast<double>(mg) * 1000.0;
  if (!(ug > -2147483648.0)) return INT32_MIN;
  if (!(ug < 2147483647.0)) return INT32_MAX;
  return static_cast<std::int32_t>(std::lround(ug));
}
}  // namespace

CanNode::CanNode(Application& application, CanTransmitter& can) : app_(application), can_(can) {}

void CanNode::start(std::uint64_t now_us) {
  start_us_ = now_us;
  next_heartbeat_us_ = now_us;
  next_telemetry_us_ = now_us + std::uint64_t{telemetry_period_ms_} * 1000U;
  started_ = true;
}

std::uint16_t CanNode::uptime_ms16(std::uint64_t now_us) const {
  return static_cast<std::uint16_t>(((now_us - start_us_) / 1000U) & 0xFFFFU);
}

bool CanNode::send_frame(const p::CanFrame& frame) {
  if (can_.transmit(frame)) {
    if ((app_.active_faults() & p::fault_bit(p::ErrorCode::can_overrun)) != 0) {
      app_.resolve_fault(p::ErrorCode::can_overrun);
    }
    return true;
  }
  app_.count_can_tx_dropped();
  app_.raise_fault(p::ErrorCode::can_overrun, 0, now_us_);
  return false;
}

template <typename M>
void CanNode::send(const M& message) {
  p::CanFrame frame;
  if (p::encode(message, app_.config().node_id, frame) == p::Result::ok) {
    send_frame(frame);
  } else {
    count_fault(app_.counters().can_tx_dropped);  // a value out of the protocol's range
  }
}

void CanNode::ack(p::MessageKind kind, std::uint8_t sequence, p::Result result,
                  std::int32_t detail) {
  send(p::make_ack(kind, sequence, result, detail));
}

p::Result CanNode::pulse_result(PulseResult r) const {
  switch (r) {
    case PulseResult::ok:
      return p::Result::ok;
    case PulseResult::duty_out_of_range:
    case PulseResult::on_time_out_of_range:
    case PulseResult::off_time_out_of_range:
    case PulseResult::count_out_of_range:
    case PulseResult::timeout_out_of_range:
    case PulseResult::thermal_budget:
      return p::Result::out_of_range;
    case PulseResult::thermal_busy:
      return p::Result::busy;
    case PulseResult::inhibited:
      return app_.node_state() == p::NodeState::fault || app_.node_state() == p::NodeState::boot
                 ? p::Result::invalid_state
                 : p::Result::actuators_disabled;
  }
  return p::Result::internal_error;
}

void CanNode::on_frame(const p::CanFrame& frame, std::uint64_t now_us) {
  now_us_ = now_us;
  p::ParsedId id{};
  if (p::parse_id(frame.id, id) != p::Result::ok) {
    // Unknown function code: count it if it would be ours (or beyond 11 bits); no ack.
    if (frame.id > p::kMaxStandardId || (frame.id & p::kMaxNodeId) == app_.config().node_id) {
      app_.count_can_unknown();
    }
    return;
  }
  if (id.node_id != app_.config().node_id) return;
  const p::MessageDescriptor& d = p::descriptor(id.kind);
  if (d.direction != p::Direction::host_to_board) {
    app_.count_can_unknown();  // a board's message with our id: not for us to act on
    return;
  }
  const p::Result r =
      p::dispatch(frame, [&](std::uint8_t, const auto& message) { handle(message, now_us); });
  if (r != p::Result::ok) {
    app_.count_can_malformed();
    const std::uint8_t sequence = d.is_command && frame.length > 0 ? frame.data[0] : 0;
    ack(id.kind, sequence, r);
  }
}

template <typename M>
void CanNode::handle(const M& m, std::uint64_t now_us) {
  using K = p::MessageKind;
  constexpr K kind = M::kKind;
  if constexpr (kind == K::host_heartbeat) {
    app_.host_heartbeat(now_us, m.actuators_enable, m.host_state);
  } else if constexpr (kind == K::vibrate_stop) {
    app_.stop_motor(now_us);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::tare || kind == K::zero || kind == K::calibrate) {
    if (pending_.active) {
      ack(kind, m.sequence, p::Result::busy);
      return;
    }
    Pending next;
    next.kind = kind;
    next.sequence = m.sequence;
    next.deadline_us = now_us + kSettlingTimeoutUs;
    next.not_before_us =
        now_us + std::uint64_t{app_.pipeline().config().stability.window_ms} * 1000U;
    next.active = true;
    if constexpr (kind == K::calibrate) {
      if (m.point == 2 && !app_.calibration_point1_taken()) {
        ack(kind, m.sequence, p::Result::out_of_range);
        return;
      }
      next.point = m.point;
      next.reference_mg = static_cast<float>(m.reference_mass_ug) * 1e-3F;
    }
    pending_ = next;
  } else if constexpr (kind == K::vibrate_pulse_train) {
    PulseTrain train;
    train.duty = static_cast<float>(m.duty_pct) / 100.0F;
    train.on_time_us = std::uint32_t{m.on_time_100us} * 100U;
    train.off_time_us = std::uint32_t{m.off_time_100us} * 100U;
    train.count = m.count;
    ack(kind, m.sequence, pulse_result(app_.start_train(train, now_us)));
  } else if constexpr (kind == K::vibrate_tap) {
    if (std::uint32_t{m.tap_period_ms} * 10U <= m.tap_on_100us) {
      ack(kind, m.sequence, p::Result::out_of_range);
      return;
    }
    const PulseResult r = app_.start_taps(
        static_cast<float>(m.duty_pct) / 100.0F, m.tap_count, std::uint32_t{m.tap_on_100us} * 100U,
        std::uint32_t{m.tap_period_ms} * 1000U, static_cast<float>(m.decay_pct) / 100.0F, now_us);
    ack(kind, m.sequence, pulse_result(r));
  } else if constexpr (kind == K::vibrate_continuous) {
    const PulseResult r = app_.start_continuous(static_cast<float>(m.duty_pct) / 100.0F,
                                                std::uint32_t{m.timeout_ms} * 1000U, now_us);
    ack(kind, m.sequence, pulse_result(r));
  } else if constexpr (kind == K::filter_config_set) {
    const StabilityConfig c = StabilityConfig::from_band(
        m.window_samples, static_cast<float>(m.stable_band_ug) * 1e-3F, m.stable_hold_ms);
    if (!app_.set_stability(c)) {
      ack(kind, m.sequence, p::Result::out_of_range);
      return;
    }
    filter_window_samples_ = c.window_ms;  // what is in force (10 ms steps, >= 20)
    filter_band_ug_ = m.stable_band_ug;
    filter_hold_ms_ = m.stable_hold_ms;
    telemetry_period_ms_ = m.telemetry_period_ms;
    next_telemetry_us_ = now_us + std::uint64_t{telemetry_period_ms_} * 1000U;
    send_filter_config(m.sequence);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::filter_config_get) {
    send_filter_config(m.sequence);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::raw_samples_request) {
    const bool started = app_.start_raw_capture(m.sample_count);
    if (started) {
      raw_header_sent_ = false;
      raw_next_index_ = 0;
    }
    ack(kind, m.sequence, started ? p::Result::ok : p::Result::busy);
  } else if constexpr (kind == K::identity_request) {
    p::Identity identity;
    identity.sequence = m.sequence;
    identity.firmware_major = kFirmwareVersionMajor;
    identity.firmware_minor = kFirmwareVersionMinor;
    identity.firmware_patch = kFirmwareVersionPatch;
    identity.protocol_major = p::kProtocolVersionMajor;
    identity.protocol_minor = p::kProtocolVersionMinor;
    identity.board_kind = app_.config().board_kind;
    identity.board_serial = static_cast<std::uint16_t>(app_.config().board_serial & 0xFFFU);
    send(identity);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::fault_status_request) {
    const FaultCounters& f = app_.faults();
    auto sat8 = [](std::uint32_t v) { return static_cast<std::uint8_t>(v > 255U ? 255U : v); };
    p::FaultStatus status;
    status.sequence = m.sequence;
    status.active_faults = app_.active_faults();
    status.latched_faults = app_.latched_faults();
    status.heartbeat_timeouts = sat8(f.heartbeat_timeouts);
    status.adc_faults = sat8(f.adc_timeouts + f.adc_out_of_range);
    status.can_errors = sat8(f.can_bus_off + f.can_malformed + f.can_unknown + f.can_tx_dropped);
    send(status);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::clear_faults) {
    app_.clear_faults(m.mask, now_us);
    ack(kind, m.sequence, p::Result::ok);
  } else if constexpr (kind == K::pan_dynamics_set) {
    const bool ok = app_.set_pan_dynamics(static_cast<float>(m.pan_natural_centihz) * 0.01F,
                                          static_cast<float>(m.pan_damping_permille) * 0.001F);
    ack(kind, m.sequence, ok ? p::Result::ok : p::Result::out_of_range);
  } else if constexpr (kind == K::calibration_date_set) {
    const bool ok = app_.set_calibration_date(m.calibration_date_days);
    ack(kind, m.sequence, ok ? p::Result::ok : p::Result::out_of_range);
  } else if constexpr (kind == K::calibration_info_request) {
    const PersistentCalibration& c = app_.persistent_calibration();
    p::CalibrationInfo info;
    info.sequence = m.sequence;
    info.calibrated = app_.calibrated();
    info.calibration_date_days = c.calibration_date_days;
    info.pan_natural_centihz =
        static_cast<std::uint16_t>(std::lround(static_cast<double>(c.pan_natural_hz) * 100.0));
    info.pan_damping_permille =
        static_cast<std::uint16_t>(std::lround(static_cast<double>(c.pan_damping) * 1000.0));
    send(info);
    ack(kind, m.sequence, p::Result::ok);
  }
}

void CanNode::send_filter_config(std::uint8_t sequence) {
  p::FilterConfig c;
  c.sequence = sequence;
  c.window_samples = filter_window_samples_;
  c.stable_band_ug = filter_band_ug_;
  c.stable_hold_ms = filter_hold_ms_;
  c.telemetry_period_ms = telemetry_period_ms_;
  send(c);
}

void CanNode::poll_pending(std::uint64_t now_us) {
  if (!pending_.active) return;
  using K = p::MessageKind;
  const bool stable = app_.reading().stable && now_us >= pending_.not_before_us;
  if (!stable) {
    if (now_us >= pending_.deadline_us) {
      pending_.active = false;
      count_fault(app_.counters().commands_refused);
      ack(pending_.kind, pending_.sequence, p::Result::not_stable);
    }
    return;
  }
  pending_.active = false;
  if (pending_.kind == K::tare || pending_.kind == K::zero) {
    const CalibrationResult r = pending_.kind == K::tare ? app_.tare() : app_.zero();
    ack(pending_.kind, pending_.sequence,
        r == CalibrationResult::ok ? p::Result::ok : p::Result::not_stable);
    return;
  }
  const CalibrationPointResult r = app_.calibrate_point(pending_.point, pending_.reference_mg);
  switch (r) {
    case CalibrationPointResult::ok: {
      std::int32_t detail = 0;
      if (pending_.point == 2) {
        const double counts_per_g =
            1000.0 / static_cast<double>(app_.pipeline().calibration().gain_mg_per_count);
        detail = static_cast<std::int32_t>(std::lround(counts_per_g));
      }
      ack(K::calibrate, pending_.sequence, p::Result::ok, detail);
      break;
    }
    case CalibrationPointResult::not_stable:
      ack(K::calibrate, pending_.sequence, p::Result::not_stable);
      break;
    case CalibrationPointResult::out_of_order:
    case CalibrationPointResult::bad_reference:
      ack(K::calibrate, pending_.sequence, p::Result::out_of_range);
      break;
    case CalibrationPointResult::invalid:
      ack(K::calibrate, pending_.sequence, p::Result::calibration_invalid);
      break;
  }
}

void CanNode::send_heartbeat(std::uint64_t now_us) {
  p::BoardHeartbeat hb;
  hb.node_state = app_.node_state();
  hb.actuators_enabled = app_.actuators_enabled();
  hb.vibrating = app_.pulse_engine().active();
  hb.calibrated = app_.calibrated();
  hb.active_faults = static_cast<std::uint16_t>(app_.active_faults() & p::kAllFaultBits);
  hb.uptime_ms = static_cast<std::uint32_t>((now_us - start_us_) / 1000U);
  send(hb);
}

void CanNode::send_telemetry(std::uint64_t now_us) {
  const ScaleReading r = app_.reading();
  p::ScaleTelemetry t;
  t.mass_ug = to_ug(r.filtered_mg);
  t.stable = r.stable;
  t.overload = app_.overload();
  t.adc_fault = !app_.adc_healthy();
  t.tared = app_.pipeline().tared();
  t.sequence = telemetry_sequence_++;
  t.timestamp_ms = uptime_ms16(now_us);
  send(t);
  p::ScaleSettled s;
  // valid: a fit exists since the last restart; converged: the estimator's criterion
  // (standard error within its threshold). confidence = 100 (1 - se / (5 max_se)), >= 0.
  const bool has_fit = app_.pipeline().settled_has_fit();
  s.valid = has_fit;
  s.converged = r.settled_valid;
  s.settled_mass_ug = has_fit ? to_ug(app_.pipeline().settled_estimate_net_mg()) : 0;
  const float max_se = app_.pipeline().config().settled.max_standard_error_mg;
  float confidence =
      has_fit ? 100.0F * (1.0F - r.settled_standard_error_mg / (5.0F * max_se)) : 0.0F;
  if (!(confidence > 0.0F)) confidence = 0.0F;
  if (confidence > 100.0F) confidence = 100.0F;
  s.confidence_pct = static_cast<std::uint8_t>(confidence);
  s.timestamp_ms = uptime_ms16(now_us);
  send(s);
}

void CanNode::poll_raw() {
  if (!app_.raw_capture_done()) return;
  const std::uint16_t count = app_.raw_capture_count();
  for (int i = 0; i < kRawFramesPerPoll; ++i) {
    if (can_.bus_off()) return;
    p::CanFrame frame;
    if (!raw_header_sent_) {
      p::RawSamplesHeader h;
      h.timestamp_us = static_cast<std::uint32_t>(app_.raw_capture_start_us() & 0xFFFFFFFFU);
      h.sample_count = count;
      h.interval_us = 1000;
      if (p::encode(h, app_.config().node_id, frame) != p::Result::ok || !can_.transmit(frame))
        return;
      raw_header_sent_ = true;
      continue;
    }
    if (raw_next_index_ >= count) {
      app_.finish_raw_capture();
      return;
    }
    p::RawSamplesData data;
    data.index = raw_next_index_;
    data.sample_a = app_.raw_sample(raw_next_index_);
    data.sample_b = raw_next_index_ + 1U < count
                        ? app_.raw_sample(static_cast<std::uint16_t>(raw_next_index_ + 1U))
                        : 0;
    if (p::encode(data, app_.config().node_id, frame) != p::Result::ok || !can_.transmit(frame))
      return;
    raw_next_index_ = static_cast<std::uint16_t>(raw_next_index_ + 2U);
  }
}

void CanNode::poll_bus(std::uint64_t now_us) {
  const bool bus_off = can_.bus_off();
  if (bus_off && !was_bus_off_) {
    app_.count_can_bus_off();
    bus_off_since_us_ = now_us;
    recovery_requested_ = false;
  }
  if (!bus_off && was_bus_off_) {
    // Back on the bus: report it now that frames can go out.
    app_.raise_fault(p::ErrorCode::can_bus_off, 0, now_us);
    app_.resolve_fault(p::ErrorCode::can_bus_off);
  }
  was_bus_off_ = bus_off;
  if (bus_off && !recovery_requested_ && now_us - bus_off_since_us_ >= kBusOffHoldOffUs) {
    can_.request_bus_off_recovery();
    recovery_requested_ = true;
  }
}

void CanNode::poll(std::uint64_t now_us) {
  now_us_ = now_us;
  if (!started_) start(now_us);
  poll_bus(now_us);
  if (was_bus_off_) return;  // nothing can be sent; periodic frames resume afterwards
  p::Emergency emergency;
  while (app_.pop_emergency(emergency)) send(emergency);
  poll_pending(now_us);
  if (now_us >= next_heartbeat_us_) {
    send_heartbeat(now_us);
    while (next_heartbeat_us_ <= now_us) next_heartbeat_us_ += kHeartbeatPeriodUs;
  }
  if (now_us >= next_telemetry_us_) {
    send_telemetry(now_us);
    const std::uint64_t period = std::uint64_t{telemetry_period_ms_} * 1000U;
    while (next_telemetry_us_ <= now_us) next_telemetry_us_ += period;
  }
  poll_raw();
}

std::uint64_t CanNode::next_deadline_us() const {
  if (was_bus_off_) return recovery_requested_ ? kNever : bus_off_since_us_ + kBusOffHoldOffUs;
  std::uint64_t next =
      next_heartbeat_us_ < next_telemetry_us_ ? next_heartbeat_us_ : next_telemetry_us_;
  if (pending_.active && pending_.deadline_us < next) next = pending_.deadline_us;
  return next;
}

}  // namespace granular::firmware
