#include "granular/rig/faulty_can_bus.hpp"

#include <algorithm>

namespace granular::rig {

FaultyCanBus::FaultyCanBus(can::CanBus& inner, const Clock& clock, std::uint64_t seed)
    : inner_(inner), clock_(clock), rng_(seed) {}

bool FaultyCanBus::chance(double p) {
  return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < p;
}

void FaultyCanBus::hold(std::deque<Held>& queue, const protocol::CanFrame& frame) {
  Nanoseconds at = clock_.now();
  if (faults.delay_max > Nanoseconds{0} && chance(faults.delay_probability)) {
    const auto lo = faults.delay_min.count(),
               hi = std::max(faults.delay_min, faults.delay_max).count();
    at += Nanoseconds{std::uniform_int_distribution<long long>(lo, hi)(rng_)};
    ++delayed;
  }
  // In order: never before the frame queued ahead of it.
  if (!queue.empty()) at = std::max(at, queue.back().at);
  queue.push_back({at, frame});
}

std::vector<protocol::CanFrame> FaultyCanBus::mutate(const protocol::CanFrame& frame) {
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

void FaultyCanBus::pump() {
  const Nanoseconds now = clock_.now();
  while (!outgoing_.empty() && outgoing_.front().at <= now) {
    if (faults.bus_off) {
      ++lost_bus_off;
    } else {
      inner_.send(outgoing_.front().frame);
    }
    outgoing_.pop_front();
  }
}

bool FaultyCanBus::send(const protocol::CanFrame& frame) {
  pump();
  if (faults.bus_off) {
    ++lost_bus_off;
    return false;
  }
  if (faults.silent) {
    ++swallowed;
    return true;
  }
  for (const auto& f : mutate(frame)) hold(outgoing_, f);
  pump();
  return true;
}

std::optional<protocol::CanFrame> FaultyCanBus::receive() {
  pump();
  while (auto f = inner_.receive()) {
    if (faults.bus_off) {
      ++lost_bus_off;
      continue;
    }
    for (const auto& m : mutate(*f)) hold(incoming_, m);
  }
  if (incoming_.empty() || incoming_.front().at > clock_.now()) return std::nullopt;
  auto f = incoming_.front().frame;
  incoming_.pop_front();
  return f;
}

can::BusStatus FaultyCanBus::status() const {
  auto s = inner_.status();
  if (faults.bus_off) s.state = can::BusState::bus_off;
  return s;
}

}  // namespace granular::rig
