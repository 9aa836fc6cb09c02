#pragma once
// Joint trajectories sampled at the EGM period, and a planner that time-parameterises
// joint-space and tool-space paths under velocity, acceleration and jerk limits.
//
// Every move is a point-to-point segment from rest to rest with the minimum-jerk (quintic)
// time law s(u) = 10u^3 - 15u^4 + 6u^5, u = t/T, whose peaks are known in closed form:
// v = 1.875 D/T, a = 5.7735 D/T^2, j = 60 D/T^3. T is the smallest duration meeting all
// limits, rounded up to whole EGM periods, so a trajectory's duration is known before it
// runs. Tool-space paths are sampled, solved by inverse kinematics sample by sample
// (nearest solution) and then checked against the joint limits; a tool-space move whose
// joint rates exceed the limits is slowed down until they hold.
#include <Eigen/Geometry>

#include <chrono>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "granular/common/clock.hpp"
#include "granular/motion/irb120.hpp"
#include "granular/motion/planned.hpp"

namespace granular::motion {

/// The EGM cycle: one reference every 4 ms.
inline constexpr Nanoseconds kEgmPeriod{std::chrono::milliseconds(4)};

/// A motion cannot be planned (unreachable pose, a limit that would be exceeded, a path
/// that leaves the container). The message says which sample and which limit. Thrown by the
/// throwing planning functions; the try_* ones return the same as a PlanFailure.
class PlanningError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The path is reachable but breaks the robot's velocity, acceleration or jerk limits at its
/// timing: a slower replay of it may hold them.
class RateLimitError : public PlanningError {
 public:
  using PlanningError::PlanningError;
};

/// A named instant inside a trajectory (e.g. "hold" of a pour), for the supervisor and logs.
struct TrajectoryMark {
  std::string name;
  std::size_t index;
};

/// Joint positions at a fixed period. Sample 0 is at t = 0; the last at duration().
class JointTrajectory {
 public:
  JointTrajectory() = default;
  /// Throws std::invalid_argument if period <= 0.
  JointTrajectory(Nanoseconds period, std::vector<JointsDeg> samples);

  [[nodiscard]] Nanoseconds period() const { return period_; }
  [[nodiscard]] const std::vector<JointsDeg>& samples() const { return samples_; }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] bool empty() const { return samples_.empty(); }
  /// (size - 1) * period; zero for 0 or 1 samples.
  [[nodiscard]] Nanoseconds duration() const;
  [[nodiscard]] double duration_s() const {
    return std::chrono::duration<double>(duration()).count();
  }
  /// Precondition: !empty().
  [[nodiscard]] const JointsDeg& front() const;
  [[nodiscard]] const JointsDeg& back() const;
  [[nodiscard]] const std::vector<TrajectoryMark>& marks() const { return marks_; }
  /// Adds a mark at the current end (the last sample).
  void mark(std::string name);

  /// Appends `next`. Its first sample must equal back() (within 1e-6 deg) and is dropped;
  /// an empty trajectory takes `next` whole. Marks are carried over. Throws
  /// std::invalid_argument on a discontinuity or a different period.
  void append(const JointTrajectory& next);

 private:
  Nanoseconds period_{kEgmPeriod};
  std::vector<JointsDeg> samples_;
  std::vector<TrajectoryMark> marks_;
};

/// Cartesian limits for the scoop frame origin and its orientation.
struct ToolLimits {
  double max_speed_mm_per_s = 50;
  double max_accel_mm_per_s2 = 200;
  double max_jerk_mm_per_s3 = 2000;
  double max_angular_speed_deg_per_s = 45;
  double max_angular_accel_deg_per_s2 = 180;
  double max_angular_jerk_deg_per_s3 = 1800;
  /// Throws std::invalid_argument unless every value > 0.
  void validate() const;
};

/// The largest joint velocity / acceleration / jerk of a sampled trajectory, computed by
/// finite differences with the robot at rest before and after, and the ratio to the limits
/// (1 = at a limit).
struct RateReport {
  JointsDeg max_speed_deg_per_s{};
  JointsDeg max_accel_deg_per_s2{};
  JointsDeg max_jerk_deg_per_s3{};
  double worst_speed_ratio = 0, worst_accel_ratio = 0, worst_jerk_ratio = 0;
};
[[nodiscard]] RateReport measure_rates(const JointTrajectory& t, const JointLimits& limits);

class TrajectoryPlanner {
 public:
  /// `move_limits`: the (careful) rates moves are timed with. The robot's own limits
  /// (positions and its hard rate limits) are what check() enforces on every trajectory.
  /// `speed_override` in (0, 1] slows every move (durations scale by 1/override).
  /// Throws std::invalid_argument for invalid limits or override, or move limits above
  /// the robot's.
  TrajectoryPlanner(Irb120 robot, JointLimits move_limits, ToolLimits tool_limits,
                    double speed_override = 1.0);

  [[nodiscard]] const Irb120& robot() const { return robot_; }
  [[nodiscard]] const JointLimits& move_limits() const { return move_limits_; }
  [[nodiscard]] const ToolLimits& tool_limits() const { return tool_limits_; }
  [[nodiscard]] double speed_override() const { return speed_override_; }

  /// Joint-space rest-to-rest move. Throws PlanningError if either end is outside the limits.
  [[nodiscard]] JointTrajectory joint_move(const JointsDeg& from, const JointsDeg& to) const;
  /// joint_move() without exceptions: the move, or why not (kOutsideLimits, kRateLimit).
  [[nodiscard]] Planned<JointTrajectory> try_joint_move(const JointsDeg& from,
                                                        const JointsDeg& to) const;
  /// Tool-space straight line of the scoop origin with orientation slerp, from the scoop
  /// pose at `from` to `goal` (base frame), timed with `tool` (default: tool_limits()) and
  /// slowed until the joint move limits hold. Throws PlanningError (unreachable or
  /// singular on the way, or limits unmet).
  [[nodiscard]] JointTrajectory linear_move(const JointsDeg& from, const Eigen::Isometry3d& goal,
                                            const ToolLimits* tool = nullptr) const;
  /// linear_move() without exceptions: the move, or why not (an IK kind of a sample,
  /// kConfigurationSwitch, kLimitsUnmet, kOutsideLimits, kRateLimit).
  [[nodiscard]] Planned<JointTrajectory> try_linear_move(const JointsDeg& from,
                                                         const Eigen::Isometry3d& goal,
                                                         const ToolLimits* tool = nullptr) const;
  /// Samples an arbitrary scoop path pose(t_s), t in [0, duration_s], at the EGM period,
  /// solving IK from `from` (pose(0) must be the scoop pose at `from` within 0.01 mm /
  /// 1e-4 rad). The duration is NOT changed: throws PlanningError if the result breaks the
  /// robot's hard limits (check()). A sample exactly on the wrist singularity is solved a
  /// fraction of a step earlier/later along the path (crossing it in the arm's plane).
  [[nodiscard]] JointTrajectory tool_path(const JointsDeg& from,
                                          const std::function<Eigen::Isometry3d(double t_s)>& pose,
                                          double duration_s) const;
  /// tool_path() without exceptions: the path, or why not; kRateLimit when only the rate
  /// limits are broken (a slower replay may hold them).
  [[nodiscard]] Planned<JointTrajectory> try_tool_path(
      const JointsDeg& from, const std::function<Eigen::Isometry3d(double t_s)>& pose,
      double duration_s) const;
  /// Standing still at `at` for `duration_s` (rounded up to whole periods). Throws
  /// PlanningError for a negative or not finite duration.
  [[nodiscard]] JointTrajectory hold(const JointsDeg& at, double duration_s) const;
  /// Throws PlanningError naming the first sample outside the joint position limits, or the
  /// worst rate above the robot's hard velocity/acceleration/jerk limits (5 % margin for
  /// the finite-difference estimate of acceleration and jerk).
  void check(const JointTrajectory& t) const;
  /// check() without exceptions: nullopt when `t` holds the robot's limits, else the first
  /// violation (kOutsideLimits, or kRateLimit for the rates).
  [[nodiscard]] std::optional<PlanFailure> violation(const JointTrajectory& t) const;

 private:
  [[nodiscard]] Planned<JointTrajectory> try_sample_scaled(
      const JointsDeg& from, const std::function<Eigen::Isometry3d(double u)>& pose_of_s,
      double duration_s) const;
  Irb120 robot_;
  JointLimits move_limits_;
  ToolLimits tool_limits_;
  double speed_override_;
};

/// Minimum-jerk time law: s(u) for u in [0, 1] (clamped outside).
[[nodiscard]] double min_jerk(double u);
/// Smallest T (s) so that a quintic move of distance d meets v, a, j peaks. 0 for d = 0.
[[nodiscard]] double min_jerk_duration_s(double distance, double max_speed, double max_accel,
                                         double max_jerk);

}  // namespace granular::motion
