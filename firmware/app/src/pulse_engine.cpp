#include "granular/firmware/pulse_engine.hpp"

#include <cmath>

namespace granular::firmware {
namespace {
constexpr std::uint64_t kNever = 0xFFFFFFFFFFFFFFFFULL;
// Tolerance of the running thermal check (float sums of bucket energies).
constexpr float kThermalTolerance = 1.001F;
}  // namespace

bool PulseLimits::valid() const {
  return std::isfinite(max_duty) && max_duty > 0.0F && max_duty <= 1.0F &&
         max_on_time_us >= PulseEngine::kResolutionUs && max_pulse_count >= 1 &&
         max_continuous_us >= PulseEngine::kResolutionUs && thermal_window_us > 0 &&
         thermal_window_us % PulseEngine::kThermalBucketUs == 0 &&
         thermal_window_us / PulseEngine::kThermalBucketUs <=
             static_cast<std::uint32_t>(PulseEngine::kMaxThermalBuckets) &&
         std::isfinite(max_average_duty) && max_average_duty > 0.0F && max_average_duty <= 1.0F;
}

PulseEngine::PulseEngine(PwmOutput& pwm, const PulseLimits& limits) : pwm_(pwm), limits_(limits) {
  if (!limits_.valid()) {
    limits_ = PulseLimits{};
    limits_valid_ = false;
  }
  bucket_count_ = static_cast<int>(limits_.thermal_window_us / kThermalBucketUs);
  pwm_.set_duty(0.0F);
}

void PulseEngine::set_output(float duty) {
  output_duty_ = duty;
  pwm_.set_duty(duty);
}

float PulseEngine::window_energy_duty_us() const {
  float sum = 0.0F;
  for (int i = 0; i < bucket_count_; ++i) sum += buckets_[i];
  return sum;
}

void PulseEngine::account(std::uint64_t now_us) {
  if (now_us <= accounted_until_us_) return;
  std::uint64_t t = accounted_until_us_;
  while (t < now_us) {
    const std::uint64_t bucket = t / kThermalBucketUs;
    const std::uint64_t bucket_end = (bucket + 1) * kThermalBucketUs;
    const std::uint64_t until = now_us < bucket_end ? now_us : bucket_end;
    buckets_[bucket % static_cast<std::uint64_t>(bucket_count_)] +=
        output_duty_ * static_cast<float>(until - t);
    t = until;
    if (t == bucket_end) {
      const std::uint64_t next = bucket + 1;
      // Entering a new bucket: it leaves the window's far end, start it empty. When idle
      // and far behind, jump: everything older than the window is zero anyway.
      if (output_duty_ == 0.0F && now_us - t > limits_.thermal_window_us) {
        for (float& b : buckets_) b = 0.0F;
        t = (now_us / kThermalBucketUs) * kThermalBucketUs;
        buckets_[(now_us / kThermalBucketUs) % static_cast<std::uint64_t>(bucket_count_)] = 0.0F;
        continue;
      }
      buckets_[next % static_cast<std::uint64_t>(bucket_count_)] = 0.0F;
    }
  }
  accounted_until_us_ = now_us;
  const float budget = limits_.max_average_duty * static_cast<float>(limits_.thermal_window_us);
  if (output_duty_ > 0.0F && window_energy_duty_us() > budget * kThermalTolerance) {
    if (thermal_cutoffs_ < 0xFFFFFFFFU) ++thermal_cutoffs_;
    mode_ = Mode::idle;
    set_output(0.0F);
  }
}

PulseResult PulseEngine::check_duty(float duty) const {
  if (!std::isfinite(duty) || duty <= 0.0F || duty > limits_.max_duty) {
    return PulseResult::duty_out_of_range;
  }
  return PulseResult::ok;
}

PulseResult PulseEngine::check_thermal(float command_window_energy, std::uint64_t now_us) {
  account(now_us);
  const float budget = limits_.max_average_duty * static_cast<float>(limits_.thermal_window_us);
  if (command_window_energy > budget) return PulseResult::thermal_budget;
  // What runs now is replaced, so only energy already spent counts.
  if (window_energy_duty_us() + command_window_energy > budget) return PulseResult::thermal_busy;
  return PulseResult::ok;
}

PulseResult PulseEngine::start_train(const PulseTrain& train, std::uint64_t now_us) {
  if (inhibited_) return PulseResult::inhibited;
  if (const PulseResult r = check_duty(train.duty); r != PulseResult::ok) return r;
  if (train.on_time_us == 0 || train.on_time_us > limits_.max_on_time_us ||
      train.on_time_us % kResolutionUs != 0) {
    return PulseResult::on_time_out_of_range;
  }
  if (train.off_time_us > limits_.max_off_time_us || train.off_time_us % kResolutionUs != 0 ||
      (train.count > 1 && train.off_time_us == 0)) {
    return PulseResult::off_time_out_of_range;
  }
  if (train.count == 0 || train.count > limits_.max_pulse_count) {
    return PulseResult::count_out_of_range;
  }
  if (!std::isfinite(train.duty_decay) || train.duty_decay < 0.0F || train.duty_decay > 1.0F) {
    return PulseResult::duty_out_of_range;
  }
  // Worst window: one starting at a pulse's rising edge.
  const std::uint64_t window = limits_.thermal_window_us;
  const std::uint64_t period = std::uint64_t{train.on_time_us} + train.off_time_us;
  std::uint64_t full = window / period;
  std::uint64_t partial = window - full * period;
  if (full >= train.count) {
    full = train.count;
    partial = 0;
  }
  if (partial > train.on_time_us) partial = train.on_time_us;
  // (With a duty decay the first window is the worst; the full duty is an upper bound.)
  const float on_us_in_window = static_cast<float>(full * train.on_time_us + partial);
  if (const PulseResult r = check_thermal(train.duty * on_us_in_window, now_us);
      r != PulseResult::ok) {
    return r;
  }
  pulse_duty_ = train.duty;
  train_ = train;
  start_us_ = now_us;
  pulse_index_ = 0;
  in_on_phase_ = true;
  mode_ = Mode::train;
  ++pulses_started_;
  set_output(train.duty);
  return PulseResult::ok;
}

PulseResult PulseEngine::start_taps(float duty, std::uint16_t count, std::uint64_t now_us) {
  return start_train(PulseTrain{duty, kTapOnTimeUs, kTapOffTimeUs, count, 0.0F}, now_us);
}

PulseResult PulseEngine::start_taps(float duty, std::uint16_t count, std::uint32_t on_time_us,
                                    std::uint32_t period_us, float duty_decay,
                                    std::uint64_t now_us) {
  if (period_us <= on_time_us) return PulseResult::off_time_out_of_range;
  return start_train(PulseTrain{duty, on_time_us, period_us - on_time_us, count, duty_decay},
                     now_us);
}

PulseResult PulseEngine::start_continuous(float duty, std::uint32_t timeout_us,
                                          std::uint64_t now_us) {
  if (inhibited_) return PulseResult::inhibited;
  if (const PulseResult r = check_duty(duty); r != PulseResult::ok) return r;
  if (timeout_us == 0 || timeout_us > limits_.max_continuous_us) {
    return PulseResult::timeout_out_of_range;
  }
  const std::uint32_t in_window =
      timeout_us < limits_.thermal_window_us ? timeout_us : limits_.thermal_window_us;
  if (const PulseResult r = check_thermal(duty * static_cast<float>(in_window), now_us);
      r != PulseResult::ok) {
    return r;
  }
  mode_ = Mode::continuous;
  continuous_end_us_ = now_us + timeout_us;
  set_output(duty);
  return PulseResult::ok;
}

void PulseEngine::stop(std::uint64_t now_us) {
  account(now_us);  // the energy up to now, at the duty that ran
  mode_ = Mode::idle;
  set_output(0.0F);
}

void PulseEngine::set_inhibited(bool inhibited, std::uint64_t now_us) {
  inhibited_ = inhibited;
  if (inhibited) stop(now_us);
}

std::uint64_t PulseEngine::next_edge_us() const {
  switch (mode_) {
    case Mode::idle:
      return kNever;
    case Mode::continuous:
      return continuous_end_us_;
    case Mode::train: {
      const std::uint64_t period = std::uint64_t{train_.on_time_us} + train_.off_time_us;
      const std::uint64_t pulse_start = start_us_ + pulse_index_ * period;
      return in_on_phase_ ? pulse_start + train_.on_time_us : pulse_start + period;
    }
  }
  return kNever;
}

void PulseEngine::update(std::uint64_t now_us) {
  while (mode_ != Mode::idle) {
    const std::uint64_t edge = next_edge_us();
    if (edge > now_us) break;
    account(edge);
    if (mode_ == Mode::idle) break;  // thermal cut
    if (mode_ == Mode::continuous) {
      mode_ = Mode::idle;
      set_output(0.0F);
    } else if (in_on_phase_) {
      in_on_phase_ = false;
      set_output(0.0F);
      if (pulse_index_ + 1 >= train_.count) mode_ = Mode::idle;
    } else {
      ++pulse_index_;
      in_on_phase_ = true;
      ++pulses_started_;
      pulse_duty_ *= 1.0F - train_.duty_decay;
      set_output(pulse_duty_);
    }
  }
  account(now_us);
}

}  // namespace granular::firmware
