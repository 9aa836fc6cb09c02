#include "granular/firmware/sim/pan_model.hpp"

#include <cmath>
#include <numbers>

namespace granular::firmware::sim {

PanModel::PanModel(const PanModelConfig& config)
    : config_(config),
      load_mg_(config.initial_load_mg),
      position_(config.initial_load_mg),
      rng_(config.seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL) {}

void PanModel::advance(double dt_s) {
  // Exact solution of the underdamped oscillator about the equilibrium load over dt.
  const double wn = 2.0 * std::numbers::pi * config_.natural_hz;
  const double zeta = config_.damping;
  const double sigma = zeta * wn;
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  const double e = std::exp(-sigma * dt_s);
  const double c = std::cos(wd * dt_s), s = std::sin(wd * dt_s);
  const double x0 = position_ - load_mg_, v0 = velocity_;
  const double x = e * (x0 * c + (v0 + sigma * x0) / wd * s);
  const double v = e * (v0 * c - (wn * wn * x0 + sigma * v0) / wd * s);
  position_ = load_mg_ + x;
  velocity_ = v;
}

double PanModel::gaussian() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  auto uniform = [this]() {
    rng_ ^= rng_ >> 12;  // xorshift64*
    rng_ ^= rng_ << 25;
    rng_ ^= rng_ >> 27;
    const std::uint64_t r = rng_ * 0x2545F4914F6CDD1DULL;
    return (static_cast<double>(r >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  };
  const double u1 = uniform(), u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  spare_ = radius * std::sin(2.0 * std::numbers::pi * u2);
  have_spare_ = true;
  return radius * std::cos(2.0 * std::numbers::pi * u2);
}

std::int32_t PanModel::sample_counts(std::uint64_t t_us) {
  if (t_us > t_us_) {
    advance(static_cast<double>(t_us - t_us_) * 1e-6);
    t_us_ = t_us;
  }
  const double reading_mg = position_ + config_.noise_mg * gaussian();
  double counts =
      static_cast<double>(config_.offset_counts) + reading_mg / config_.gain_mg_per_count;
  if (counts > 8388607.0) counts = 8388607.0;
  if (counts < -8388608.0) counts = -8388608.0;
  return static_cast<std::int32_t>(std::lround(counts));
}

}  // namespace granular::firmware::sim
