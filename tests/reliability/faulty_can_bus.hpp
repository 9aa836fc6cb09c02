#pragma once
// A fault-injecting CanBus decorator for the reliability tests: wraps the host's endpoint of
// a bus, so `send` is host -> board and `receive` is board -> host. Seeded, deterministic.
//   drop:      the frame is lost (a CRC error on a real bus ends the same way: the
//              controller discards it)
//   truncate:  the frame arrives with a shorter data length (a malformed frame the
//              application must refuse and count)
//   duplicate: the frame arrives twice
//   delay:     the frame arrives between delay_min and delay_max later (per direction, in
//              order: CAN never reorders frames of one sender)
//   silent:    nothing the host sends reaches the bus (a host that hangs)
//   bus_off:   send() fails and status() says bus_off (the controller left the bus)
#include <deque>
#include <random>

#include "granular/can/can_bus.hpp"
#include "granular/common/clock.hpp"

namespace reliability {

struct CanFaults {
  double drop = 0, truncate = 0, duplicate = 0;
  granular::Nanoseconds delay_min{0}, delay_max{0};
  bool silent = false;
  bool bus_off = false;
};

class FaultyCanBus final : public granular::can::CanBus {
 public:
  FaultyCanBus(granular::can::CanBus& inner, const granular::Clock& clock, std::uint64_t seed)
      : inner_(inner), clock_(clock), rng_(seed) {}

  CanFaults faults;  ///< change at any time
  std::uint64_t dropped = 0, truncated = 0, duplicated = 0, delayed = 0, swallowed = 0;

  bool send(const granular::protocol::CanFrame& frame) override {
    if (faults.bus_off) return false;
    if (faults.silent) {
      ++swallowed;
      return true;
    }
    auto out = mutate(frame);
    for (const auto& f : out) inner_.send(f);
    return true;
  }

  std::optional<granular::protocol::CanFrame> receive() override {
    while (auto f = inner_.receive()) {
      for (const auto& m : mutate(*f)) incoming_.push_back({release_time(), m});
    }
    if (incoming_.empty() || incoming_.front().at > clock_.now()) return std::nullopt;
    auto f = incoming_.front().frame;
    incoming_.pop_front();
    return f;
  }

  [[nodiscard]] granular::can::BusStatus status() const override {
    auto s = inner_.status();
    if (faults.bus_off) s.state = granular::can::BusState::bus_off;
    return s;
  }
  [[nodiscard]] std::string name() const override { return "faulty(" + inner_.name() + ")"; }

 private:
  struct Held {
    granular::Nanoseconds at;
    granular::protocol::CanFrame frame;
  };
  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  granular::Nanoseconds release_time() {
    if (faults.delay_max <= granular::Nanoseconds{0}) return clock_.now();
    const auto lo = faults.delay_min.count(), hi = faults.delay_max.count();
    const granular::Nanoseconds d{std::uniform_int_distribution<long long>(lo, hi)(rng_)};
    ++delayed;
    // In order: never before the frame queued ahead of it.
    const auto at = clock_.now() + d;
    return incoming_.empty() ? at : std::max(at, incoming_.back().at);
  }
  std::vector<granular::protocol::CanFrame> mutate(const granular::protocol::CanFrame& frame) {
    if (chance(faults.drop)) {
      ++dropped;
      return {};
    }
    auto f = frame;
    if (f.length > 0 && chance(faults.truncate)) {
      f.length = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, f.length - 1)(rng_));
      ++truncated;
    }
    if (chance(faults.duplicate)) {
      ++duplicated;
      return {f, f};
    }
    return {f};
  }

  granular::can::CanBus& inner_;
  const granular::Clock& clock_;
  std::mt19937_64 rng_;
  std::deque<Held> incoming_;
};

}  // namespace reliability
