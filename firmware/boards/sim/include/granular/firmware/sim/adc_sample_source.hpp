#pragma once
// What the simulated board's ADC samples: raw signed 24-bit counts at a time in
// microseconds. hil/ implements it with the world's scale pan; PanModel is a stand-in.
#include <cstdint>

namespace granular::firmware::sim {

class AdcSampleSource {
 public:
  /// Raw counts at t_us. Called with non-decreasing t_us, once per ADC conversion.
  virtual std::int32_t sample_counts(std::uint64_t t_us) = 0;

 protected:
  ~AdcSampleSource() = default;
};

}  // namespace granular::firmware::sim
