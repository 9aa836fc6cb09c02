#include "granular/endeffector/board_calibration.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>
#include <numeric>

#include "granular/common/errors.hpp"

namespace granular::endeffector {
namespace {

void require(const CommandResult& r, const std::string& what) {
  if (!r.ok()) throw CellFault(fmt::format("{}: {}", what, r.message));
}

struct FitPoint {
  double hz = 0, zeta = 0, rss = 0;
};

/// Least-squares fit of m, B, C at one (hz, zeta); the residual sum of squares.
double rss_at(const std::vector<double>& t, const std::vector<double>& y, double hz, double zeta) {
  const double wn = 2.0 * std::numbers::pi * hz;
  const double sigma = zeta * wn, wd = wn * std::sqrt(1.0 - zeta * zeta);
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d aty = Eigen::Vector3d::Zero();
  double yy = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double e = std::exp(-sigma * t[i]);
    const Eigen::Vector3d a(1.0, e * std::cos(wd * t[i]), e * std::sin(wd * t[i]));
    ata += a * a.transpose();
    aty += a * y[i];
    yy += y[i] * y[i];
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d theta = ldlt.solve(aty);
  return std::max(0.0, yy - theta.dot(aty));  // ||y - A theta||^2 at the optimum
}

}  // namespace

unsigned today_days_since_1970() {
  // The calendar day, not a duration: the one place the host reads the wall calendar.
  const std::time_t now = std::time(nullptr);
  return static_cast<unsigned>(now / 86400);
}

std::string calendar_date(unsigned days_since_1970) {
  if (days_since_1970 == 0) return "no date";
  const std::time_t t = static_cast<std::time_t>(days_since_1970) * 86400;
  std::tm tm{};
  gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02}", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday);
}

/// Runs `command` until the board does not answer not_stable, or the wait runs out.
template <typename Command>
CommandResult when_stable(const CalibrationWait& wait, Command&& command) {
  CommandResult r = command();
  if (wait.clock == nullptr) return r;
  const Nanoseconds deadline = wait.clock->now() + wait.settle_timeout;
  while (r.status == CommandStatus::rejected && r.board_result == protocol::Result::not_stable &&
         wait.clock->now() + wait.retry_pause < deadline) {
    wait.clock->sleep_for(wait.retry_pause);
    r = command();
  }
  return r;
}

LoadCellCalibration calibrate_load_cell(EndEffectorClient& board, double reference_mass_mg,
                                        unsigned date_days, const Instruct& instruct,
                                        const CalibrationWait& wait) {
  if (!(reference_mass_mg > 0.0) || reference_mass_mg > 1e6)
    throw UsageError(fmt::format("the known weight must be > 0 mg and at most 1000 g, not {} mg",
                                 reference_mass_mg));
  instruct("Empty the pan (nothing on it, the draught shield closed).");
  require(when_stable(wait, [&] { return board.calibrate_point(1, 0.0); }),
          "calibration point 1 (empty pan)");
  instruct(fmt::format("Put the known weight of {} mg on the pan.", reference_mass_mg));
  const CommandResult point2 =
      when_stable(wait, [&] { return board.calibrate_point(2, reference_mass_mg); });
  require(point2, fmt::format("calibration point 2 ({} mg)", reference_mass_mg));
  LoadCellCalibration out;
  out.gain_counts_per_g = point2.detail;
  // The host weighs the source's material: its zero is the empty source container.
  instruct("Take the weight off and put the empty source container on the pan.");
  require(when_stable(wait, [&] { return board.zero(); }),
          "zeroing with the empty source container");
  require(board.set_calibration_date(date_days), "recording the calibration date");
  out.date_days = date_days;
  const Reply<CalibrationInfo> info = board.calibration_info();
  require(info.result, "reading the calibration page back");
  if (!info.value.calibrated || info.value.calibration_date_days != date_days)
    throw CellFault(
        "the board did not keep the calibration (its page reads back uncalibrated "
        "or without the date)");
  out.info = info.value;
  return out;
}

PanIdentification fit_pan_step(const std::vector<double>& t_s, const std::vector<double>& counts,
                               const PanIdentificationSettings& settings) {
  const std::size_t n = std::min(t_s.size(), counts.size());
  if (n < 400) throw CellFault(fmt::format("pan identification: only {} samples recorded", n));
  // The rest before the step: the first 100 samples.
  const std::size_t rest_n = 100;
  const double rest = std::accumulate(counts.begin(), counts.begin() + rest_n, 0.0) / rest_n;
  double var = 0.0;
  for (std::size_t i = 0; i < rest_n; ++i) var += (counts[i] - rest) * (counts[i] - rest);
  const double sd = std::max(std::sqrt(var / (rest_n - 1)), 0.5);
  // The end: the mean of the last 10 % (the pan nearly at rest again).
  const std::size_t tail_n = std::max<std::size_t>(n / 10, 50);
  const double end =
      std::accumulate(counts.begin() + static_cast<std::ptrdiff_t>(n - tail_n), counts.end(), 0.0) /
      static_cast<double>(tail_n);
  const double step = end - rest;
  if (std::fabs(step) < settings.min_step_sigmas * sd)
    throw CellFault(fmt::format(
        "pan identification: no clear step recorded (the reading moved {:.0f} ADC counts, the "
        "noise is {:.1f}): put the weight on the pan while it records",
        step, sd));
  std::size_t onset = rest_n;
  while (onset < n && std::fabs(counts[onset] - rest) < 0.1 * std::fabs(step)) ++onset;
  const double t0 = t_s[std::min(onset, n - 1)] + settings.fit_delay_ms / 1000.0;
  std::vector<double> t, y;
  for (std::size_t i = onset; i < n; ++i) {
    if (t_s[i] < t0) continue;
    t.push_back(t_s[i] - t0);
    y.push_back(counts[i] - end);
  }
  if (t.size() < 200)
    throw CellFault("pan identification: the step came too late in the recording");
  // Grids narrowing around the least residual: log-spaced frequency, linear damping.
  double lo_hz = 0.1, hi_hz = 50.0, lo_z = 0.02, hi_z = 0.95;
  FitPoint best{0, 0, std::numeric_limits<double>::infinity()};
  for (int round = 0; round < 5; ++round) {
    constexpr int kHz = 24, kZeta = 16;
    for (int i = 0; i < kHz; ++i) {
      const double hz = lo_hz * std::pow(hi_hz / lo_hz, i / double(kHz - 1));
      for (int j = 0; j < kZeta; ++j) {
        const double z = lo_z + (hi_z - lo_z) * j / double(kZeta - 1);
        const double r = rss_at(t, y, hz, z);
        if (r < best.rss) best = {hz, z, r};
      }
    }
    const double hz_ratio = std::pow(hi_hz / lo_hz, 2.0 / (kHz - 1));
    const double z_span = 2.0 * (hi_z - lo_z) / (kZeta - 1);
    lo_hz = std::max(0.1, best.hz / hz_ratio);
    hi_hz = std::min(50.0, best.hz * hz_ratio);
    lo_z = std::max(0.02, best.zeta - z_span);
    hi_z = std::min(0.95, best.zeta + z_span);
  }
  PanIdentification out;
  out.natural_hz = best.hz;
  out.damping = best.zeta;
  out.step_counts = step;
  out.residual_counts = std::sqrt(best.rss / static_cast<double>(t.size()));
  out.samples = t.size();
  if (out.residual_counts > 10.0 * sd + 0.05 * std::fabs(step))
    throw CellFault(fmt::format(
        "pan identification: the recording does not look like a pan settling after one step "
        "(fit residual {:.1f} counts against noise {:.1f}): put the weight on once, gently, "
        "and keep the cell still",
        out.residual_counts, sd));
  return out;
}

PanIdentification identify_pan(EndEffectorClient& board, Clock& clock, const Instruct& instruct,
                               const PanIdentificationSettings& settings) {
  if (!(settings.record_s >= 2.0 && settings.record_s <= 60.0))
    throw UsageError("pan identification: record between 2 and 60 s");
  instruct(fmt::format(
      "Have a weight ready (a few grams). When you go on, the board records {:.0f} s: put the "
      "weight on the pan in the first second, all at once, and let go.",
      settings.record_s));
  std::vector<double> t_s, counts;
  std::uint32_t first_us = 0;
  std::uint64_t wrap = 0, last_us = 0;
  const Nanoseconds until =
      clock.now() + std::chrono::milliseconds(static_cast<long long>(settings.record_s * 1000));
  while (clock.now() < until) {
    const Reply<RawSampleBatch> batch = board.request_raw_samples(protocol::kMaxRawSamples);
    require(batch.result, "recording raw samples");
    // Board time is microseconds mod 2^32: unwrap it.
    std::uint64_t start_us = wrap + batch.value.board_time_us;
    if (!t_s.empty() && start_us < last_us) {
      wrap += std::uint64_t{1} << 32;
      start_us += std::uint64_t{1} << 32;
    }
    if (t_s.empty()) first_us = batch.value.board_time_us;
    for (std::size_t i = 0; i < batch.value.counts.size(); ++i) {
      const std::uint64_t at_us = start_us + i * batch.value.interval_us;
      t_s.push_back(static_cast<double>(at_us - first_us) * 1e-6);
      counts.push_back(batch.value.counts[i]);
      last_us = at_us;
    }
  }
  PanIdentification id = fit_pan_step(t_s, counts, settings);
  require(board.set_pan_dynamics(id.natural_hz, id.damping), "storing the pan's dynamics");
  // What the board stores is rounded to its steps: report that.
  const Reply<CalibrationInfo> info = board.calibration_info();
  require(info.result, "reading the calibration page back");
  id.natural_hz = info.value.pan_natural_hz;
  id.damping = info.value.pan_damping;
  return id;
}

}  // namespace granular::endeffector
