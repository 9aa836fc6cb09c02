#pragma once
// Low-pass filter of the scale signal: a second-order Butterworth section (biquad) from the
// bilinear transform with pre-warping, direct form II transposed, in single precision.
//
// Why this filter: it is maximally flat in the pass band (no ripple that would look like a
// mass change), rolls off at -40 dB/decade (50 Hz mains pick-up and the ADC's white noise
// above the corner are cut), costs five multiplications per sample on the Cortex-M4F FPU,
// and has a short, known delay. Defaults: corner 10 Hz at 1 kHz sampling. Its group delay
// at low frequency is sqrt(2) / (2 pi f_c) (22.5 ms at 10 Hz): a ramp of r mg/s is seen
// with a lag of r * delay mg (0.0225 r mg at 10 Hz). The white-noise bandwidth is about
// 1.11 f_c, so raw noise sigma shrinks by sqrt(1.11 f_c / (f_s / 2)) (0.15 at the default).
//
// Precision: the poles sit close to z = 1, so rounding in the recursion is amplified about
// 1 / (1 + a1 + a2) (~260 at the default). The recursion therefore runs on deviations from
// an anchor that follows the output (moved whenever the deviation exceeds kReanchorMg), so
// a 50 g gross load filters as precisely as a 1 mg one.
//
// The settled-value estimator does not look at this filter's output (it fits the
// spike-rejected signal directly), so the filter's delay does not slow the estimate.
namespace granular::firmware {

class ButterworthLowPass {
 public:
  /// Designs the filter. Returns false (and leaves the filter as it was) unless
  /// 0 < corner_hz < 0.45 * sample_rate_hz and both are finite.
  bool configure(float corner_hz, float sample_rate_hz);
  /// Filters one sample. A non-finite input is refused: the state is kept and the last
  /// output returned. The first sample after reset() initialises the state to steady state
  /// at that value (no start-up transient from zero).
  float filter(float input);
  /// Forgets the state; the next sample starts it again.
  void reset() { initialised_ = false; }

  [[nodiscard]] float corner_hz() const { return corner_hz_; }
  /// Group delay at DC in seconds: sqrt(2) / (2 pi f_c) for this design.
  [[nodiscard]] float group_delay_s() const;
  [[nodiscard]] float output() const { return output_; }
  /// Coefficients, for tests: y = b0 x + b1 x1 + b2 x2 - a1 y1 - a2 y2.
  [[nodiscard]] float b0() const { return b0_; }
  [[nodiscard]] float b1() const { return b1_; }
  [[nodiscard]] float b2() const { return b2_; }
  [[nodiscard]] float a1() const { return a1_; }
  [[nodiscard]] float a2() const { return a2_; }

 private:
  float corner_hz_ = 0.0F;
  float b0_ = 1.0F, b1_ = 0.0F, b2_ = 0.0F, a1_ = 0.0F, a2_ = 0.0F;
  static constexpr float kReanchorMg = 1.0F;
  float anchor_ = 0.0F;
  float s1_ = 0.0F, s2_ = 0.0F;
  float output_ = 0.0F;
  bool initialised_ = false;
};

}  // namespace granular::firmware
