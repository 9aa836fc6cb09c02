#include "granular/firmware/sim/simulated_board.hpp"

#include <algorithm>
#include <cstring>

namespace granular::firmware::sim {

bool SimulatedBoard::Can::transmit(const protocol::CanFrame& frame) {
  if (bus_off_flag) return false;
  if (size >= capacity) {
    ++overflows;
    return false;
  }
  queue[(head + size) % capacity] = frame;
  ++size;
  return true;
}

bool SimulatedBoard::Flash::read(std::uint8_t* destination, std::size_t length) const {
  if (length > bytes.size()) return false;
  std::memcpy(destination, bytes.data(), length);
  return true;
}

bool SimulatedBoard::Flash::erase_and_write(const std::uint8_t* source, std::size_t length) {
  if (length > bytes.size()) return false;
  bytes.fill(0xFF);
  std::memcpy(bytes.data(), source, length);
  return true;
}

SimulatedBoard::SimulatedBoard(AdcSampleSource& adc, std::uint8_t node_id,
                               const SimulatedBoardOptions& options)
    : adc_(adc), options_(options) {
  options_.application.node_id = node_id;
  if (options_.adc_period_us == 0) options_.adc_period_us = 1000;
  can_.capacity = std::clamp<std::size_t>(options_.transmit_queue_frames, 1, kMaxTransmitQueue);
  boot(ResetCause::power_on);
}

void SimulatedBoard::boot(ResetCause cause) {
  node_.reset();
  application_.reset();
  pwm_.duty = 0.0F;
  application_.emplace(Hardware{pwm_, can_, dog_, flash_}, options_.application, cause);
  node_.emplace(*application_, can_);
  application_->start(now_us_);
  node_->start(now_us_);
  last_feed_us_ = now_us_;
  next_adc_us_ = (now_us_ / options_.adc_period_us + 1) * options_.adc_period_us;
}

void SimulatedBoard::reset(ResetCause cause) {
  ++resets_;
  boot(cause);
}

void SimulatedBoard::force_bus_off(std::uint32_t recovery_us) {
  can_.bus_off_flag = true;
  can_.recovery_requested = false;
  can_.recovery_us = recovery_us;
}

void SimulatedBoard::step(std::uint64_t t_us) {
  now_us_ = t_us;
  if (can_.bus_off_flag && can_.recovery_requested) {
    if (can_.recovery_done_us == 0) can_.recovery_done_us = t_us + can_.recovery_us;
    if (t_us >= can_.recovery_done_us) {
      can_.bus_off_flag = false;
      can_.recovery_requested = false;
      can_.recovery_done_us = 0;
    }
  }
  if (!adc_stalled_ && t_us == next_adc_us_) {
    application_->on_adc_sample(adc_.sample_counts(t_us), t_us);
  }
  if (t_us >= next_adc_us_) next_adc_us_ += options_.adc_period_us;
  dog_.fed = false;
  application_->poll(t_us);
  node_->poll(t_us);
  if (dog_.fed) {
    last_feed_us_ = t_us;
  } else if (t_us - last_feed_us_ > options_.watchdog_timeout_us) {
    reset(ResetCause::watchdog);
  }
}

void SimulatedBoard::run_until(std::uint64_t now_us) {
  while (now_us_ < now_us) {
    std::uint64_t t = std::min(next_adc_us_, now_us);
    t = std::min(t, application_->next_deadline_us());
    t = std::min(t, node_->next_deadline_us());
    if (can_.bus_off_flag && can_.recovery_requested && can_.recovery_done_us != 0) {
      t = std::min(t, can_.recovery_done_us);
    }
    if (t <= now_us_) t = now_us_ + 1;  // a deadline already due: handle it in the next us
    step(t);
  }
}

void SimulatedBoard::deliver(const protocol::CanFrame& frame) {
  if (can_.bus_off_flag) return;
  node_->on_frame(frame, now_us_);
}

bool SimulatedBoard::pop_transmit(protocol::CanFrame& frame) {
  if (can_.size == 0) return false;
  frame = can_.queue[can_.head];
  can_.head = (can_.head + 1) % can_.capacity;
  --can_.size;
  return true;
}

}  // namespace granular::firmware::sim
