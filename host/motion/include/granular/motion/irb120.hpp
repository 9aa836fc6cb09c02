#pragma once
// ABB IRB 120-3/0.58: forward and analytic inverse kinematics, joint limits, the scoop's
// tool centre point (TCP).
//
// Units: joints in degrees at this interface, positions in mm, poses as Eigen::Isometry3d
// (rotation + translation in mm). Frames: see docs/conventions.md (base, tool0, scoop).
//
// Forward kinematics uses the URDF joint chain of docs/reference/irb120.md; the
// inverse is the ortho-parallel (OPW) closed form with the reference's parameters and
// returns all 8 solutions. Tests check both against the standard DH table.
#include <Eigen/Geometry>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "granular/motion/planned.hpp"

namespace granular::motion {

/// Six joint angles, degrees, axis 1 first (ABB and ROS numbers are the same).
using JointsDeg = std::array<double, 6>;

/// Thrown for poses the arm cannot take: out of reach, singular, or only outside the
/// joint limits. `kind()` tells which; the message says where.
class KinematicsError : public std::runtime_error {
 public:
  enum class Kind { kUnreachable, kSingular, kOutsideLimits };
  KinematicsError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  [[nodiscard]] Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// Per-axis limits. Defaults: ABB datasheet ranges and speeds; accelerations and jerks are
/// conservative placeholders (the datasheet publishes none), configurable from YAML.
struct JointLimits {
  JointsDeg min_deg{-165, -110, -110, -160, -120, -400};
  JointsDeg max_deg{165, 110, 70, 160, 120, 400};
  JointsDeg max_speed_deg_per_s{250, 250, 250, 320, 320, 420};
  JointsDeg max_accel_deg_per_s2{50, 50, 50, 64, 64, 84};
  JointsDeg max_jerk_deg_per_s3{500, 500, 500, 640, 640, 840};

  /// True when every joint lies inside [min, max] (inclusive, with `tolerance_deg`).
  [[nodiscard]] bool within(const JointsDeg& q, double tolerance_deg = 0.0) const;
  /// Throws std::invalid_argument unless min < max and every rate limit > 0.
  void validate() const;
};

/// The scoop's TCP: scoop frame = tool0 * translate(0, 0, 140 mm) * Ry(180 deg). With the
/// flange pointing straight down (tool0 z = -base z) and tool0 x = -base x (the natural
/// pose with joint 6 at 0), the scoop is level (scoop +z = base +z) and its lip points
/// along base +x. So the flange sits 140 mm above the scoop floor along the scoop's +z.
[[nodiscard]] Eigen::Isometry3d default_scoop_tcp();
/// The same TCP with the flange `offset_mm` above the scoop floor (a cell file's
/// scooper.tcp_offset_mm). Throws std::invalid_argument unless 0 < offset_mm <= 1000.
[[nodiscard]] Eigen::Isometry3d scoop_tcp(double offset_mm);

/// The arm model. Immutable after construction; cheap to copy.
class Irb120 {
 public:
  /// Default limits and the default scoop TCP.
  Irb120();
  /// Throws std::invalid_argument for invalid limits.
  Irb120(JointLimits limits, const Eigen::Isometry3d& tcp);

  [[nodiscard]] const JointLimits& limits() const { return limits_; }
  [[nodiscard]] const Eigen::Isometry3d& tcp() const { return tcp_; }

  /// Pose of tool0 (the flange) in the base frame. Any joint values (limits not checked).
  [[nodiscard]] Eigen::Isometry3d forward(const JointsDeg& q) const;
  /// Pose of the scoop frame in the base frame: forward(q) * tcp().
  [[nodiscard]] Eigen::Isometry3d scoop_pose_in_base(const JointsDeg& q) const;

  /// All (up to 8) analytic solutions for a tool0 pose, joint limits NOT applied, angles
  /// normalised to (-180, 180]. Empty when the wrist centre is out of reach. Throws
  /// KinematicsError(kSingular) when the wrist centre lies on axis 1 (shoulder singularity).
  [[nodiscard]] std::vector<JointsDeg> inverse_all(const Eigen::Isometry3d& tool0_in_base) const;
  /// inverse_all() without exceptions: the solutions (maybe none), or a PlanFailure kSingular
  /// (shoulder singularity) or kUnreachable (a pose that is not finite).
  [[nodiscard]] Planned<std::vector<JointsDeg>> try_inverse_all(
      const Eigen::Isometry3d& tool0_in_base) const;

  /// The solution nearest `current` (max joint distance) inside the joint limits; axis 6
  /// uses its whole +/-400 deg range (+/-360 deg candidates). Throws KinematicsError:
  /// kUnreachable (out of reach), kSingular (wrist singular: |q5| below
  /// `wrist_singularity_deg`, or shoulder singular), kOutsideLimits (solutions exist but
  /// none within the limits). Never returns NaN.
  [[nodiscard]] JointsDeg inverse(const Eigen::Isometry3d& tool0_in_base,
                                  const JointsDeg& current) const;
  /// inverse() for a desired scoop pose (tool0 = scoop * tcp^-1).
  [[nodiscard]] JointsDeg inverse_scoop(const Eigen::Isometry3d& scoop_in_base,
                                        const JointsDeg& current) const;
  /// inverse() without exceptions, for searches: the same solution, or a PlanFailure of kind
  /// kUnreachable, kSingular or kOutsideLimits with the message inverse() would throw.
  [[nodiscard]] Planned<JointsDeg> try_inverse(const Eigen::Isometry3d& tool0_in_base,
                                               const JointsDeg& current) const;
  /// try_inverse() for a desired scoop pose.
  [[nodiscard]] Planned<JointsDeg> try_inverse_scoop(const Eigen::Isometry3d& scoop_in_base,
                                                     const JointsDeg& current) const;

  /// Solutions with |q5| below this (deg) are refused as wrist-singular (q4 and q6 are
  /// then ill-defined: only their sum is). Default 0.01 deg.
  void set_wrist_singularity_deg(double d) { wrist_singularity_deg_ = d; }
  [[nodiscard]] double wrist_singularity_deg() const { return wrist_singularity_deg_; }

 private:
  JointLimits limits_;
  Eigen::Isometry3d tcp_;
  Eigen::Isometry3d tcp_inverse_;
  double wrist_singularity_deg_ = 0.01;
};

/// Convenience for the world and tools: the default model's scoop_pose_in_base(q).
[[nodiscard]] Eigen::Isometry3d scoop_pose_in_base(const JointsDeg& q);

/// Max |a_i - b_i| over the six joints, degrees.
[[nodiscard]] double max_joint_distance_deg(const JointsDeg& a, const JointsDeg& b);

}  // namespace granular::motion
