#include "granular/motion/trajectory.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "granular/common/angles.hpp"
namespace granular::motion {
namespace {

double period_s(Nanoseconds p) {
  return std::chrono::duration<double>(p).count();
}

/// Whole periods in duration_s (rounded up), or kInvalidPath for a negative or not finite
/// duration.
Planned<std::size_t> periods_for(double duration_s, Nanoseconds period) {
  if (!(duration_s >= 0) || !std::isfinite(duration_s))
    return PlanFailure{PlanFailureKind::kInvalidPath,
                       fmt::format("invalid duration {} s", duration_s)};
  const double n = std::ceil(duration_s / period_s(period) - 1e-9);
  return static_cast<std::size_t>(std::max(0.0, n));
}
}  // namespace

JointTrajectory::JointTrajectory(Nanoseconds period, std::vector<JointsDeg> samples)
    : period_(period), samples_(std::move(samples)) {
  if (period <= Nanoseconds{0}) throw std::invalid_argument("trajectory period must be > 0");
}

Nanoseconds JointTrajectory::duration() const {
  return samples_.size() < 2 ? Nanoseconds{0} : period_ * static_cast<long>(samples_.size() - 1);
}

const JointsDeg& JointTrajectory::front() const {
  if (samples_.empty()) throw std::logic_error("front() of an empty trajectory");
  return samples_.front();
}
const JointsDeg& JointTrajectory::back() const {
  if (samples_.empty()) throw std::logic_error("back() of an empty trajectory");
  return samples_.back();
}

void JointTrajectory::mark(std::string name) {
  marks_.push_back({std::move(name), samples_.empty() ? 0 : samples_.size() - 1});
}

void JointTrajectory::append(const JointTrajectory& next) {
  if (next.empty()) return;
  if (next.period_ != period_) throw std::invalid_argument("append: different sample periods");
  if (samples_.empty()) {
    const auto old_marks = marks_;
    *this = next;
    marks_.insert(marks_.begin(), old_marks.begin(), old_marks.end());
    return;
  }
  if (max_joint_distance_deg(samples_.back(), next.front()) > 1e-6)
    throw std::invalid_argument(fmt::format("append: trajectory jumps by {:.6f} deg",
                                            max_joint_distance_deg(samples_.back(), next.front())));
  const std::size_t base = samples_.size() - 1;
  samples_.insert(samples_.end(), next.samples_.begin() + 1, next.samples_.end());
  for (const auto& m : next.marks_) marks_.push_back({m.name, base + m.index});
}

void ToolLimits::validate() const {
  for (double v :
       {max_speed_mm_per_s, max_accel_mm_per_s2, max_jerk_mm_per_s3, max_angular_speed_deg_per_s,
        max_angular_accel_deg_per_s2, max_angular_jerk_deg_per_s3})
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument("tool limits must all be > 0");
}

double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 + u * (-15 + 6 * u));
}

double min_jerk_duration_s(double d, double v, double a, double j) {
  d = std::abs(d);
  if (d == 0) return 0;
  return std::max({1.875 * d / v, std::sqrt(5.773502691896258 * d / a), std::cbrt(60.0 * d / j)});
}

RateReport measure_rates(const JointTrajectory& t, const JointLimits& limits) {
  RateReport r;
  if (t.empty()) return r;
  const double dt = period_s(t.period());
  // Pad with rest (3 copies of each end) so starting/stopping is measured too.
  std::vector<JointsDeg> s(3, t.front());
  s.insert(s.end(), t.samples().begin(), t.samples().end());
  s.insert(s.end(), 3, t.back());
  for (std::size_t k = 0; k + 3 < s.size(); ++k) {
    for (std::size_t i = 0; i < 6; ++i) {
      const double v = (s[k + 1][i] - s[k][i]) / dt;
      const double a = (s[k + 2][i] - 2 * s[k + 1][i] + s[k][i]) / (dt * dt);
      const double j = (s[k + 3][i] - 3 * s[k + 2][i] + 3 * s[k + 1][i] - s[k][i]) / (dt * dt * dt);
      r.max_speed_deg_per_s[i] = std::max(r.max_speed_deg_per_s[i], std::abs(v));
      r.max_accel_deg_per_s2[i] = std::max(r.max_accel_deg_per_s2[i], std::abs(a));
      r.max_jerk_deg_per_s3[i] = std::max(r.max_jerk_deg_per_s3[i], std::abs(j));
    }
  }
  for (std::size_t i = 0; i < 6; ++i) {
    r.worst_speed_ratio =
        std::max(r.worst_speed_ratio, r.max_speed_deg_per_s[i] / limits.max_speed_deg_per_s[i]);
    r.worst_accel_ratio =
        std::max(r.worst_accel_ratio, r.max_accel_deg_per_s2[i] / limits.max_accel_deg_per_s2[i]);
    r.worst_jerk_ratio =
        std::max(r.worst_jerk_ratio, r.max_jerk_deg_per_s3[i] / limits.max_jerk_deg_per_s3[i]);
  }
  return r;
}

TrajectoryPlanner::TrajectoryPlanner(Irb120 robot, JointLimits move_limits, ToolLimits tool_limits,
                                     double speed_override)
    : robot_(std::move(robot)),
      move_limits_(move_limits),
      tool_limits_(tool_limits),
      speed_override_(speed_override) {
  move_limits_.validate();
  tool_limits_.validate();
  for (std::size_t i = 0; i < 6; ++i)
    if (move_limits_.max_speed_deg_per_s[i] > robot_.limits().max_speed_deg_per_s[i] ||
        move_limits_.max_accel_deg_per_s2[i] > robot_.limits().max_accel_deg_per_s2[i] ||
        move_limits_.max_jerk_deg_per_s3[i] > robot_.limits().max_jerk_deg_per_s3[i])
      throw std::invalid_argument(
          fmt::format("move limits of joint {} exceed the robot's limits", i + 1));
  if (!(speed_override > 0 && speed_override <= 1.0))
    throw std::invalid_argument(fmt::format("speed override {} outside (0, 1]", speed_override));
}

JointTrajectory TrajectoryPlanner::joint_move(const JointsDeg& from, const JointsDeg& to) const {
  return try_joint_move(from, to).value_or_throw();
}

Planned<JointTrajectory> TrajectoryPlanner::try_joint_move(const JointsDeg& from,
                                                           const JointsDeg& to) const {
  const JointLimits& lim = robot_.limits();
  if (!lim.within(from, 1e-9) || !lim.within(to, 1e-9))
    return PlanFailure{PlanFailureKind::kOutsideLimits,
                       "joint_move: start or goal outside the joint limits"};
  double t = 0;
  for (std::size_t i = 0; i < 6; ++i)
    t = std::max(t, min_jerk_duration_s(to[i] - from[i], move_limits_.max_speed_deg_per_s[i],
                                        move_limits_.max_accel_deg_per_s2[i],
                                        move_limits_.max_jerk_deg_per_s3[i]));
  t /= speed_override_;
  const Planned<std::size_t> periods = periods_for(t, kEgmPeriod);
  if (!periods) return periods.failure();
  const std::size_t n = *periods;
  std::vector<JointsDeg> samples;
  samples.reserve(n + 1);
  for (std::size_t k = 0; k <= n; ++k) {
    const double s = n == 0 ? 1.0 : min_jerk(static_cast<double>(k) / static_cast<double>(n));
    JointsDeg q;
    for (std::size_t i = 0; i < 6; ++i) q[i] = from[i] + s * (to[i] - from[i]);
    samples.push_back(q);
  }
  JointTrajectory out(kEgmPeriod, std::move(samples));
  if (auto broken = violation(out)) return *std::move(broken);
  return out;
}

Planned<JointTrajectory> TrajectoryPlanner::try_sample_scaled(
    const JointsDeg& from, const std::function<Eigen::Isometry3d(double)>& pose_of_s,
    double duration_s) const {
  const Planned<std::size_t> periods = periods_for(duration_s, kEgmPeriod);
  if (!periods) return periods.failure();
  const std::size_t n = *periods;
  std::vector<JointsDeg> samples;
  samples.reserve(n + 1);
  samples.push_back(from);
  JointsDeg q = from;
  for (std::size_t k = 1; k <= n; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(n);
    // A path that crosses the wrist singularity (q5 = 0) exactly, e.g. a tilt in the arm's
    // plane of symmetry, may put a sample on it: that sample is solved a few percent of a
    // step earlier or later along the path (deviation < 30 % of one 4 ms step's motion).
    bool solved = false;
    for (double nudge : {0.0, -0.05, 0.05, -0.15, 0.15, -0.3, 0.3}) {
      const Planned<JointsDeg> ik = robot_.try_inverse_scoop(
          pose_of_s(std::clamp(u + nudge / static_cast<double>(n), 0.0, 1.0)), q);
      if (ik) {
        q = *ik;
        solved = true;
        break;
      }
      if (ik.failure().kind != PlanFailureKind::kSingular || nudge == 0.3 || k == n)
        return PlanFailure{ik.failure().kind,
                           fmt::format("tool path sample {} of {}: {}", k, n, ik.failure().reason)};
    }
    if (!solved)
      return PlanFailure{PlanFailureKind::kSingular,
                         fmt::format("tool path sample {} of {}: singular", k, n)};
    if (max_joint_distance_deg(q, samples.back()) > 30.0)
      return PlanFailure{
          PlanFailureKind::kConfigurationSwitch,
          fmt::format("tool path sample {}: inverse kinematics switched configuration", k)};
    samples.push_back(q);
  }
  return JointTrajectory(kEgmPeriod, std::move(samples));
}

JointTrajectory TrajectoryPlanner::linear_move(const JointsDeg& from, const Eigen::Isometry3d& goal,
                                               const ToolLimits* tool) const {
  return try_linear_move(from, goal, tool).value_or_throw();
}

Planned<JointTrajectory> TrajectoryPlanner::try_linear_move(const JointsDeg& from,
                                                            const Eigen::Isometry3d& goal,
                                                            const ToolLimits* tool) const {
  const ToolLimits& tl = tool ? *tool : tool_limits_;
  const Eigen::Isometry3d start = robot_.scoop_pose_in_base(from);
  const Eigen::Vector3d p0 = start.translation(), p1 = goal.translation();
  const Eigen::Quaterniond q0(start.linear()), q1(goal.linear());
  const double dist = (p1 - p0).norm();
  const double angle_deg = rad_to_deg_stepwise(q0.angularDistance(q1));
  double t = std::max(
      min_jerk_duration_s(dist, tl.max_speed_mm_per_s, tl.max_accel_mm_per_s2,
                          tl.max_jerk_mm_per_s3),
      min_jerk_duration_s(angle_deg, tl.max_angular_speed_deg_per_s,
                          tl.max_angular_accel_deg_per_s2, tl.max_angular_jerk_deg_per_s3));
  t /= speed_override_;
  auto pose_of_u = [&](double u) {
    const double s = min_jerk(u);
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q0.slerp(s, q1).toRotationMatrix();
    p.translation() = p0 + s * (p1 - p0);
    return p;
  };
  for (int attempt = 0; attempt < 8; ++attempt) {
    Planned<JointTrajectory> out = try_sample_scaled(from, pose_of_u, t);
    if (!out) return out;
    const RateReport r = measure_rates(*out, move_limits_);
    const double ratio = std::max(
        {r.worst_speed_ratio, std::sqrt(r.worst_accel_ratio), std::cbrt(r.worst_jerk_ratio)});
    if (ratio <= 1.0) {
      if (auto broken = violation(*out)) return *std::move(broken);
      return out;
    }
    t *= ratio * 1.05;
  }
  return PlanFailure{PlanFailureKind::kLimitsUnmet,
                     "linear_move: could not meet the joint limits (path close to a singularity?)"};
}

JointTrajectory TrajectoryPlanner::tool_path(const JointsDeg& from,
                                             const std::function<Eigen::Isometry3d(double)>& pose,
                                             double duration_s) const {
  return try_tool_path(from, pose, duration_s).value_or_throw();
}

Planned<JointTrajectory> TrajectoryPlanner::try_tool_path(
    const JointsDeg& from, const std::function<Eigen::Isometry3d(double)>& pose,
    double duration_s) const {
  const Eigen::Isometry3d start = robot_.scoop_pose_in_base(from), p0 = pose(0.0);
  if ((start.translation() - p0.translation()).norm() > 0.01 ||
      Eigen::Quaterniond(start.linear()).angularDistance(Eigen::Quaterniond(p0.linear())) > 1e-4)
    return PlanFailure{PlanFailureKind::kInvalidPath,
                       "tool_path: the path does not start at the scoop pose of the start joints"};
  const Planned<std::size_t> periods = periods_for(duration_s, kEgmPeriod);
  if (!periods) return periods.failure();
  const std::size_t n = *periods;
  const double total = n == 0 ? 0.0 : static_cast<double>(n) * period_s(kEgmPeriod);
  Planned<JointTrajectory> out = try_sample_scaled(
      from, [&](double u) { return pose(u * total); }, total);
  if (!out) return out;
  if (auto broken = violation(*out)) return *std::move(broken);
  return out;
}

JointTrajectory TrajectoryPlanner::hold(const JointsDeg& at, double duration_s) const {
  const std::size_t n = periods_for(duration_s, kEgmPeriod).value_or_throw();
  return JointTrajectory(kEgmPeriod, std::vector<JointsDeg>(n + 1, at));
}

void TrajectoryPlanner::check(const JointTrajectory& t) const {
  if (const auto broken = violation(t)) throw_plan_failure(*broken);
}

std::optional<PlanFailure> TrajectoryPlanner::violation(const JointTrajectory& t) const {
  const JointLimits& lim = robot_.limits();
  for (std::size_t k = 0; k < t.size(); ++k)
    if (!lim.within(t.samples()[k], 1e-9))
      return PlanFailure{PlanFailureKind::kOutsideLimits,
                         fmt::format("sample {} (t = {:.3f} s) is outside the joint limits", k,
                                     static_cast<double>(k) * period_s(t.period()))};
  const RateReport r = measure_rates(t, lim);
  if (r.worst_speed_ratio > 1.0 + 1e-9 || r.worst_accel_ratio > 1.05 || r.worst_jerk_ratio > 1.05)
    return PlanFailure{
        PlanFailureKind::kRateLimit,
        fmt::format("trajectory exceeds the robot's rate limits: speed x{:.3f}, acceleration "
                    "x{:.3f}, jerk x{:.3f} of the limit",
                    r.worst_speed_ratio, r.worst_accel_ratio, r.worst_jerk_ratio)};
  return std::nullopt;
}

void throw_plan_failure(const PlanFailure& failure) {
  if (failure.kind == PlanFailureKind::kRateLimit) throw RateLimitError(failure.reason);
  throw PlanningError(failure.reason);
}

}  // namespace granular::motion
