// IRB120 kinematics: URDF chain forward, OPW closed-form inverse (written from the
// parameters and method summary in docs/reference/irb120.md).
#include "granular/motion/irb120.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "granular/common/angles.hpp"
namespace granular::motion {
namespace {

// OPW parameters (mm), reference sheet.
constexpr double kA1 = 0.0;
constexpr double kA2 = -70.0;
constexpr double kB = 0.0;
constexpr double kC1 = 290.0;
constexpr double kC2 = 270.0;
constexpr double kC3 = 302.0;
constexpr double kC4 = 72.0;
constexpr std::array<double, 6> kOffsetRad{0, 0, -pi / 2, 0, 0, 0};

/// The KinematicsError a failure of the inverse kinematics stands for.
[[noreturn]] void throw_kinematics_error(const PlanFailure& f) {
  const KinematicsError::Kind kind =
      f.kind == PlanFailureKind::kSingular        ? KinematicsError::Kind::kSingular
      : f.kind == PlanFailureKind::kOutsideLimits ? KinematicsError::Kind::kOutsideLimits
                                                  : KinematicsError::Kind::kUnreachable;
  throw KinematicsError(kind, f.reason);
}

double wrap_pi(double a) {
  a = std::fmod(a + pi, 2 * pi);
  if (a <= 0) a += 2 * pi;
  return a - pi;
}

Eigen::Isometry3d rot(const Eigen::Vector3d& axis, double angle_rad) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
  return t;
}

Eigen::Isometry3d trans(double x, double y, double z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

}  // namespace

bool JointLimits::within(const JointsDeg& q, double tolerance_deg) const {
  for (std::size_t i = 0; i < 6; ++i) {
    if (!(q[i] >= min_deg[i] - tolerance_deg && q[i] <= max_deg[i] + tolerance_deg)) return false;
  }
  return true;
}

void JointLimits::validate() const {
  for (std::size_t i = 0; i < 6; ++i) {
    if (!(min_deg[i] < max_deg[i]))
      throw std::invalid_argument(
          fmt::format("joint {}: min {} >= max {}", i + 1, min_deg[i], max_deg[i]));
    if (!(max_speed_deg_per_s[i] > 0 && max_accel_deg_per_s2[i] > 0 && max_jerk_deg_per_s3[i] > 0))
      throw std::invalid_argument(
          fmt::format("joint {}: speed, acceleration and jerk limits must be > 0", i + 1));
  }
}

Eigen::Isometry3d default_scoop_tcp() {
  return scoop_tcp(140.0);
}

Eigen::Isometry3d scoop_tcp(double offset_mm) {
  if (!(offset_mm > 0 && offset_mm <= 1000))
    throw std::invalid_argument(
        fmt::format("scoop TCP offset {} mm: must be in (0, 1000]", offset_mm));
  return trans(0, 0, offset_mm) * rot(Eigen::Vector3d::UnitY(), pi);
}

Irb120::Irb120() : Irb120(JointLimits{}, default_scoop_tcp()) {}

Irb120::Irb120(JointLimits limits, const Eigen::Isometry3d& tcp)
    : limits_(limits), tcp_(tcp), tcp_inverse_(tcp.inverse()) {
  limits_.validate();
}

Eigen::Isometry3d Irb120::forward(const JointsDeg& q) const {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                        z = Eigen::Vector3d::UnitZ();
  return rot(z, deg_to_rad(q[0])) * trans(0, 0, 290) * rot(y, deg_to_rad(q[1])) * trans(0, 0, 270) *
         rot(y, deg_to_rad(q[2])) * trans(0, 0, 70) * rot(x, deg_to_rad(q[3])) * trans(302, 0, 0) *
         rot(y, deg_to_rad(q[4])) * trans(72, 0, 0) * rot(x, deg_to_rad(q[5])) * rot(y, pi / 2);
}

Eigen::Isometry3d Irb120::scoop_pose_in_base(const JointsDeg& q) const {
  return forward(q) * tcp_;
}

std::vector<JointsDeg> Irb120::inverse_all(const Eigen::Isometry3d& pose) const {
  Planned<std::vector<JointsDeg>> all = try_inverse_all(pose);
  if (!all) throw_kinematics_error(all.failure());
  return std::move(all).value();
}

Planned<std::vector<JointsDeg>> Irb120::try_inverse_all(const Eigen::Isometry3d& pose) const {
  const Eigen::Matrix3d r = pose.linear();
  const Eigen::Vector3d c = pose.translation() - kC4 * r.col(2);  // wrist centre
  if (!c.allFinite() || !r.allFinite())
    return PlanFailure{PlanFailureKind::kUnreachable, "pose is not finite"};
  const double horiz2 = c.x() * c.x() + c.y() * c.y();
  if (std::sqrt(horiz2) < 1e-6)
    return PlanFailure{
        PlanFailureKind::kSingular,
        fmt::format("shoulder singularity: wrist centre ({:.3f}, {:.3f}, {:.3f}) mm on axis 1",
                    c.x(), c.y(), c.z())};
  const double nx1 = std::sqrt(horiz2 - kB * kB) - kA1;
  const double t1 = std::atan2(c.y(), c.x());
  const double t2 = std::atan2(kB, nx1 + kA1);
  const double th1_a = t1 - t2;
  const double th1_b = t1 + t2 - pi;
  const double dz = c.z() - kC1;
  const double s1sq = nx1 * nx1 + dz * dz;
  const double s2sq = (nx1 + 2 * kA1) * (nx1 + 2 * kA1) + dz * dz;
  const double ksq = kA2 * kA2 + kC3 * kC3;
  const double k = std::sqrt(ksq);
  const double s1 = std::sqrt(s1sq), s2 = std::sqrt(s2sq);
  const double tmp8 = std::atan2(kA2, kC3);

  struct Arm {
    double th1, th2, th3;
  };
  std::vector<Arm> arms;
  // Facing solutions (axis 1 toward the wrist centre).
  const double cos_a = (s1sq + kC2 * kC2 - ksq) / (2 * s1 * kC2);
  const double cos_b = (s1sq - kC2 * kC2 - ksq) / (2 * kC2 * k);
  if (std::abs(cos_a) <= 1.0 && std::abs(cos_b) <= 1.0) {
    const double tmp3 = std::acos(cos_a), tmp4 = std::atan2(nx1, dz), tmp7 = std::acos(cos_b);
    arms.push_back({th1_a, -tmp3 + tmp4, tmp7 - tmp8});
    arms.push_back({th1_a, tmp3 + tmp4, -tmp7 - tmp8});
  }
  // Back-bending solutions (axis 1 turned by 180 deg).
  const double cos_c = (s2sq + kC2 * kC2 - ksq) / (2 * s2 * kC2);
  const double cos_d = (s2sq - kC2 * kC2 - ksq) / (2 * kC2 * k);
  if (std::abs(cos_c) <= 1.0 && std::abs(cos_d) <= 1.0) {
    const double tmp5 = std::acos(cos_c), tmp6 = std::atan2(nx1 + 2 * kA1, dz),
                 tmp9 = std::acos(cos_d);
    arms.push_back({th1_b, -tmp5 - tmp6, tmp9 - tmp8});
    arms.push_back({th1_b, tmp5 - tmp6, -tmp9 - tmp8});
  }

  std::vector<JointsDeg> out;
  for (const Arm& a : arms) {
    const double sn1 = std::sin(a.th1), cs1 = std::cos(a.th1);
    const double s23 = std::sin(a.th2 + a.th3), c23 = std::cos(a.th2 + a.th3);
    const double m = r(0, 2) * s23 * cs1 + r(1, 2) * s23 * sn1 + r(2, 2) * c23;
    const double th5 = std::atan2(std::sqrt(std::max(0.0, 1 - m * m)), m);
    const double th4 = std::atan2(r(1, 2) * cs1 - r(0, 2) * sn1,
                                  r(0, 2) * c23 * cs1 + r(1, 2) * c23 * sn1 - r(2, 2) * s23);
    const double th6 = std::atan2(r(0, 1) * s23 * cs1 + r(1, 1) * s23 * sn1 + r(2, 1) * c23,
                                  -r(0, 0) * s23 * cs1 - r(1, 0) * s23 * sn1 - r(2, 0) * c23);
    const std::array<std::array<double, 6>, 2> wrists{
        {{a.th1, a.th2, a.th3, th4, th5, th6}, {a.th1, a.th2, a.th3, th4 + pi, -th5, th6 - pi}}};
    for (const auto& w : wrists) {
      JointsDeg q{};
      for (std::size_t i = 0; i < 6; ++i) q[i] = rad_to_deg(wrap_pi(w[i] + kOffsetRad[i]));
      bool finite = true;
      for (double v : q) finite = finite && std::isfinite(v);
      if (finite) out.push_back(q);
    }
  }
  return out;
}

JointsDeg Irb120::inverse(const Eigen::Isometry3d& pose, const JointsDeg& current) const {
  Planned<JointsDeg> q = try_inverse(pose, current);
  if (!q) throw_kinematics_error(q.failure());
  return *q;
}

Planned<JointsDeg> Irb120::try_inverse(const Eigen::Isometry3d& pose,
                                       const JointsDeg& current) const {
  const Planned<std::vector<JointsDeg>> solved = try_inverse_all(pose);
  if (!solved) return solved.failure();
  const std::vector<JointsDeg>& all = *solved;
  const Eigen::Vector3d p = pose.translation();
  if (all.empty())
    return PlanFailure{PlanFailureKind::kUnreachable,
                       fmt::format("tool0 pose at ({:.2f}, {:.2f}, {:.2f}) mm is out of reach",
                                   p.x(), p.y(), p.z())};
  bool singular_seen = false;
  double best_distance = std::numeric_limits<double>::infinity();
  JointsDeg best{};
  for (JointsDeg q : all) {
    if (std::abs(q[4]) < wrist_singularity_deg_) {
      singular_seen = true;
      continue;
    }
    // Axis 6 (and any axis whose range exceeds 360 deg): try the +/-360 deg equivalents.
    for (int k6 = -2; k6 <= 2; ++k6) {
      JointsDeg cand = q;
      cand[5] = q[5] + 360.0 * k6;
      if (!limits_.within(cand)) continue;
      const double d = max_joint_distance_deg(cand, current);
      if (d < best_distance) {
        best_distance = d;
        best = cand;
      }
    }
  }
  if (std::isfinite(best_distance)) return best;
  if (singular_seen)
    return PlanFailure{
        PlanFailureKind::kSingular,
        fmt::format("tool0 pose at ({:.2f}, {:.2f}, {:.2f}) mm is wrist-singular (|q5| < {} deg)",
                    p.x(), p.y(), p.z(), wrist_singularity_deg_)};
  return PlanFailure{
      PlanFailureKind::kOutsideLimits,
      fmt::format("tool0 pose at ({:.2f}, {:.2f}, {:.2f}) mm: no solution within the joint limits",
                  p.x(), p.y(), p.z())};
}

JointsDeg Irb120::inverse_scoop(const Eigen::Isometry3d& scoop_in_base,
                                const JointsDeg& current) const {
  return inverse(scoop_in_base * tcp_inverse_, current);
}

Planned<JointsDeg> Irb120::try_inverse_scoop(const Eigen::Isometry3d& scoop_in_base,
                                             const JointsDeg& current) const {
  return try_inverse(scoop_in_base * tcp_inverse_, current);
}

Eigen::Isometry3d scoop_pose_in_base(const JointsDeg& q) {
  static const Irb120 robot;
  return robot.scoop_pose_in_base(q);
}

double max_joint_distance_deg(const JointsDeg& a, const JointsDeg& b) {
  double d = 0;
  for (std::size_t i = 0; i < 6; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

}  // namespace granular::motion
