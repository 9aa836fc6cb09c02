#pragma once
// Spike rejection on raw ADC counts: a causal Hampel filter.
//
// The newest sample x is compared with the median m of the last kWindow samples (x
// included). If |x - m| > max(k * 1.4826 * MAD, floor) the sample is an outlier and m is
// output instead; otherwise x passes unchanged, so there is no delay for ordinary samples.
// MAD is the median absolute deviation of the window; 1.4826 * MAD estimates the standard
// deviation of Gaussian noise. A ramp passes (its newest sample sits 1.5 MAD above the
// median); an ideal instantaneous step is held back for (kWindow - 1) / 2 samples until the
// median has moved to the new level; a single-sample glitch is removed entirely.
#include <cstdint>

namespace granular::firmware {

class HampelFilter {
 public:
  static constexpr int kWindow = 7;

  /// threshold_sigmas: k (> 0, typically 3); floor_counts: smallest rejection distance in
  /// counts (>= 0), so that quantised quiet signals (MAD = 0) do not reject every change.
  HampelFilter(float threshold_sigmas, std::int32_t floor_counts);

  /// Filters one sample. Until the window is full, samples pass unchanged. O(kWindow^2),
  /// no allocation; not reentrant (call from one context).
  std::int32_t filter(std::int32_t raw_counts);
  /// True if the last call replaced its sample.
  [[nodiscard]] bool last_rejected() const { return last_rejected_; }
  /// Forgets the history (after a calibration change or an ADC restart).
  void reset();

 private:
  float threshold_sigmas_;
  std::int32_t floor_counts_;
  std::int32_t window_[kWindow] = {};
  int count_ = 0;
  int next_ = 0;
  bool last_rejected_ = false;
};

}  // namespace granular::firmware
