#pragma once
// Discrete dynamic movement primitives (Ijspeert, Nakanishi, Hoffmann, Pastor, Schaal 2013),
// one per dimension sharing a canonical system, fitted by locally weighted regression.
//
//   tau * dz/dt = alpha (beta (g - y) - z) + s * f(x),   tau * dy/dt = z,
//   tau * dx/dt = -alpha_x x,   f(x) = x * sum_i psi_i(x) w_i / sum_i psi_i(x)
//
// s scales the forcing term: by default (g - y0) / (g_demo - y0_demo) per dimension (so a
// rescaled start/goal rescales the motion), 1 for a dimension whose demonstrated
// displacement is below `min_displacement`; callers may give s explicitly (e.g. to scale
// a dimension whose start and goal coincide, like the pitch of a scoop stroke).
#include <Eigen/Core>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace granular::motion {

struct DmpParameters {
  int basis_count = 150;  // 150 fit the shipped demonstrations to ~0.1 mm
  double alpha = 100.0;   // spring gain; beta = alpha / 4 (critically damped)
  double alpha_x = 2.0;   // canonical decay over the duration
  double min_displacement = 1e-3;
  double integration_step_s = 0.0005;
};

/// A demonstration: strictly increasing times (s) and one row of values per time.
struct Demonstration {
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> y;
};

class Dmp {
 public:
  /// Fits the primitive to the demonstration (resampled uniformly, derivatives by central
  /// differences). Throws std::invalid_argument for fewer than 10 samples, non-increasing
  /// times, rows of different sizes, or invalid parameters.
  static Dmp fit(const Demonstration& demo, DmpParameters params = {});

  [[nodiscard]] std::size_t dimensions() const { return static_cast<std::size_t>(y0_.size()); }
  [[nodiscard]] double demo_duration_s() const { return tau_; }
  [[nodiscard]] const Eigen::VectorXd& demo_start() const { return y0_; }
  [[nodiscard]] const Eigen::VectorXd& demo_goal() const { return g_; }

  /// Integrates from start to goal over `duration_s`, returning values at t = 0, dt, ...,
  /// duration (n + 1 rows, n = duration / sample_period rounded up). `forcing_scale`
  /// overrides s per dimension when given. Throws std::invalid_argument for wrong sizes or
  /// a non-positive duration/period.
  [[nodiscard]] std::vector<Eigen::VectorXd> rollout(
      const Eigen::VectorXd& start, const Eigen::VectorXd& goal, double duration_s,
      double sample_period_s, const std::optional<Eigen::VectorXd>& forcing_scale = {}) const;

 private:
  /// f(x) of every dimension into f[0..dims).
  void forcing_all(double x, double* f) const;

  /// f(x(t_k)) for every integration step k of a rollout of duration tau with step h
  /// (x(t) is the canonical system, the same for every start, goal and scale), row-major
  /// steps x dims. Rollouts of the same duration (every stroke of a primitive at its
  /// demonstrated duration) share one table instead of re-evaluating the 150 basis
  /// functions at every 0.5 ms step.
  struct ForcingTable {
    double tau = 0, h = 0;
    std::size_t steps = 0;
    std::vector<double> f;
  };
  struct ForcingCache {
    std::mutex mutex;
    std::vector<std::shared_ptr<const ForcingTable>> tables;  // newest last
  };
  static constexpr std::size_t kMaxForcingTables = 8;
  [[nodiscard]] std::shared_ptr<const ForcingTable> forcing_table(double tau, double h,
                                                                  std::size_t steps) const;
  DmpParameters p_;
  double tau_ = 1;
  Eigen::VectorXd y0_, g_;
  Eigen::VectorXd centres_, widths_;
  Eigen::MatrixXd weights_;  // dims x basis
  // Shared by copies of this Dmp (same weights); thread-safe.
  std::shared_ptr<ForcingCache> cache_ = std::make_shared<ForcingCache>();
};

}  // namespace granular::motion
