#include "granular/firmware/spike_filter.hpp"

namespace granular::firmware {
namespace {

template <typename T>
T median_of(T* values, int n) {
  for (int i = 1; i < n; ++i) {  // insertion sort: n is 7
    T v = values[i];
    int j = i - 1;
    while (j >= 0 && values[j] > v) {
      values[j + 1] = values[j];
      --j;
    }
    values[j + 1] = v;
  }
  return values[n / 2];
}

std::int32_t abs_diff(std::int32_t a, std::int32_t b) {
  return a > b ? a - b : b - a;
}

}  // namespace

HampelFilter::HampelFilter(float threshold_sigmas, std::int32_t floor_counts)
    : threshold_sigmas_(threshold_sigmas > 0.0F ? threshold_sigmas : 3.0F),
      floor_counts_(floor_counts >= 0 ? floor_counts : 0) {}

void HampelFilter::reset() {
  count_ = 0;
  next_ = 0;
  last_rejected_ = false;
}

std::int32_t HampelFilter::filter(std::int32_t raw_counts) {
  window_[next_] = raw_counts;
  next_ = (next_ + 1) % kWindow;
  last_rejected_ = false;
  if (count_ < kWindow) {
    ++count_;
    return raw_counts;
  }
  std::int32_t sorted[kWindow];
  for (int i = 0; i < kWindow; ++i) sorted[i] = window_[i];
  const std::int32_t median = median_of(sorted, kWindow);
  std::int32_t deviations[kWindow];
  for (int i = 0; i < kWindow; ++i) deviations[i] = abs_diff(window_[i], median);
  const std::int32_t mad = median_of(deviations, kWindow);
  float limit = threshold_sigmas_ * 1.4826F * static_cast<float>(mad);
  if (limit < static_cast<float>(floor_counts_)) limit = static_cast<float>(floor_counts_);
  if (static_cast<float>(abs_diff(raw_counts, median)) > limit) {
    last_rejected_ = true;
    return median;
  }
  return raw_counts;
}

}  // namespace granular::firmware
