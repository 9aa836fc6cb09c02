#pragma once
// Identifies a scale pan's second-order dynamics from a noise-free step response, as a
// commissioning engineer would: a second-order ARX fit y[k+1] = a1 y[k] + a2 y[k-1] + b to
// the pan's position every 5 ms for 4 s after a 100 mg step, its poles back to (wn, zeta).
#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <opencv2/core.hpp>
#include <vector>

#include "granular/world/scale_model.hpp"

namespace granular::testing {

struct IdentifiedPan {
  double natural_frequency_hz = 0.0;
  double damping_ratio = 0.0;
};

/// `pan` is a copy: it is stepped here. Noise and drift should be off.
inline IdentifiedPan identify_pan(world::ScaleModel pan) {
  using namespace std::chrono_literals;
  constexpr double dt = 0.005;
  Nanoseconds t = std::chrono::duration_cast<Nanoseconds>(1s);
  pan.advance_to(t);
  const double start = pan.displacement_mg();
  pan.set_load_mg(start + 100.0);
  std::vector<double> y;
  for (int k = 0; k < 800; ++k) {
    y.push_back(pan.displacement_mg() - start);
    t += 5ms;
    pan.advance_to(t);
  }
  cv::Mat ata = cv::Mat::zeros(3, 3, CV_64F), atb = cv::Mat::zeros(3, 1, CV_64F);
  for (std::size_t k = 1; k + 1 < y.size(); ++k) {
    const double row[3] = {y[k], y[k - 1], 1.0};
    for (int i = 0; i < 3; ++i) {
      atb.at<double>(i) += row[i] * y[k + 1];
      for (int j = 0; j < 3; ++j) ata.at<double>(i, j) += row[i] * row[j];
    }
  }
  cv::Mat p;
  cv::solve(ata, atb, p, cv::DECOMP_SVD);
  const double a1 = p.at<double>(0), a2 = p.at<double>(1);
  // A pole of z^2 - a1 z - a2, and s = ln(z) / dt.
  const std::complex<double> z = 0.5 * (a1 + std::sqrt(std::complex<double>(a1 * a1 + 4.0 * a2)));
  const std::complex<double> s = std::log(z) / dt;
  const double wn = std::abs(s);
  return {wn / (2.0 * std::numbers::pi), -s.real() / wn};
}

}  // namespace granular::testing
