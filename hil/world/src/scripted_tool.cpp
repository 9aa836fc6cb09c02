#include "granular/world/scripted_tool.hpp"

#include <cmath>
#include <stdexcept>

#include "granular/common/angles.hpp"

namespace granular::world {
Eigen::Isometry3d scoop_pose_with_lip_at(const Eigen::Vector3d& lip, double heading_deg,
                                         double tilt_deg, const ScoopGeometry& scoop) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(deg_to_rad(heading_deg), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(deg_to_rad(tilt_deg), Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  pose.translation() = lip - pose.linear() * Eigen::Vector3d(scoop.floor_length_mm / 2.0, 0.0, 0.0);
  return pose;
}

ScriptedTool::ScriptedTool(World& world, const Eigen::Isometry3d& start_pose, Nanoseconds start,
                           Nanoseconds period)
    : world_(world), pose_(start_pose), now_(start), period_(period) {
  if (period <= Nanoseconds{0}) throw std::invalid_argument("ScriptedTool: period must be > 0");
  world_.step(now_, pose_, 0.0);
}

void ScriptedTool::tick(const Eigen::Isometry3d& pose, double drive) {
  const Nanoseconds next = now_ + period_;
  for (Nanoseconds t = now_ + std::chrono::milliseconds(1); t <= next;
       t += std::chrono::milliseconds(1))
    last_counts_ = world_.scale_adc_counts(t);
  now_ = next;
  pose_ = pose;
  world_.step(now_, pose_, drive);
}

void ScriptedTool::move_to(const Eigen::Isometry3d& target, double duration_s, double drive) {
  if (!(duration_s > 0.0))
    throw std::invalid_argument("ScriptedTool::move_to: duration must be > 0");
  const Eigen::Isometry3d from = pose_;
  const Eigen::Quaterniond q0(from.linear()), q1(target.linear());
  const double period_s = std::chrono::duration<double>(period_).count();
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / period_s)));
  for (int i = 1; i <= steps; ++i) {
    const double u = static_cast<double>(i) / steps;
    const double s = 0.5 - 0.5 * std::cos(pi * u);
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q0.slerp(s, q1).toRotationMatrix();
    p.translation() = from.translation() + s * (target.translation() - from.translation());
    tick(p, drive);
  }
}

void ScriptedTool::tilt_to(double tilt_deg, double accel, double drive, double max_speed) {
  if (!(accel > 0.0) || !(max_speed > 0.0))
    throw std::invalid_argument("ScriptedTool::tilt_to: acceleration and speed must be > 0");
  const Eigen::Vector3d ex = pose_.linear().col(0), ez = pose_.linear().col(2);
  const double current = rad_to_deg(std::atan2(-ex.z(), ez.z()));
  const double delta = tilt_deg - current, dist = std::abs(delta);
  // Trapezoidal (or triangular) speed profile.
  const double v_peak = std::min(max_speed, std::sqrt(dist * accel));
  const double t_acc = v_peak / accel, d_acc = 0.5 * accel * t_acc * t_acc;
  const double t_cruise = v_peak > 0 ? (dist - 2 * d_acc) / v_peak : 0.0;
  const double total_s = 2 * t_acc + t_cruise;
  const Eigen::Isometry3d from = pose_;
  const double period_s = std::chrono::duration<double>(period_).count();
  const int steps = std::max(1, static_cast<int>(std::ceil(total_s / period_s)));
  for (int i = 1; i <= steps; ++i) {
    const double t = total_s * i / steps;
    double angle;
    if (t < t_acc)
      angle = 0.5 * accel * t * t;
    else if (t < t_acc + t_cruise)
      angle = d_acc + v_peak * (t - t_acc);
    else
      angle = dist - 0.5 * accel * (total_s - t) * (total_s - t);
    Eigen::Isometry3d p = from;
    p.linear() = from.linear() * Eigen::AngleAxisd(deg_to_rad(std::copysign(angle, delta)),
                                                   Eigen::Vector3d::UnitY());
    tick(p, drive);
  }
}

void ScriptedTool::hold(double duration_s, double drive) {
  const double period_s = std::chrono::duration<double>(period_).count();
  const int steps = static_cast<int>(std::ceil(duration_s / period_s));
  for (int i = 0; i < steps; ++i) tick(pose_, drive);
}

namespace {
Eigen::Vector3d in_base(const WorldConfig& cell, const Eigen::Vector2d& xy, double z) {
  return cell.source.floor_centre_in_base_mm + Eigen::Vector3d(xy.x(), xy.y(), z);
}
}  // namespace

void scoop_stroke(ScriptedTool& tool, const WorldConfig& cell, const Eigen::Vector2d& start,
                  const Eigen::Vector2d& end, double pitch_deg, double speed_mm_per_s) {
  const Eigen::Vector2d d = end - start;
  const double heading = rad_to_deg(std::atan2(d.y(), d.x()));
  const ScoopGeometry& g = cell.scoop;
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, start, 15.0), heading, pitch_deg, g), 1.0);
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, start, 0.0), heading, pitch_deg, g), 0.5);
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, end, 0.0), heading, pitch_deg, g),
               std::max(0.1, 1.5 * d.norm() / speed_mm_per_s));  // cosine profile: mean speed
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, end, 25.0), heading, 0.0, g), 0.8);
}

void pile_stroke(ScriptedTool& tool, const WorldConfig& cell, const Eigen::Vector2d& start,
                 const Eigen::Vector2d& end, double speed_mm_per_s) {
  const Eigen::Vector2d d = end - start;
  const double heading = rad_to_deg(std::atan2(d.y(), d.x()));
  const ScoopGeometry& g = cell.scoop;
  const double plough = 85.0;
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, start, 15.0), heading, plough, g), 1.0);
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, start, 0.0), heading, plough, g), 0.5);
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, end, 0.0), heading, plough, g),
               std::max(0.1, 1.5 * d.norm() / speed_mm_per_s));
  tool.move_to(scoop_pose_with_lip_at(in_base(cell, end, 20.0), heading, plough, g), 0.5);
}

void pour_into_target(ScriptedTool& tool, const WorldConfig& cell, double tilt_deg, double accel,
                      double hold_s, double return_accel_deg_per_s2) {
  const Eigen::Vector3d above = cell.target.floor_centre_in_base_mm +
                                Eigen::Vector3d(0, 0, cell.target.wall_height_mm + 15.0);
  const Eigen::Vector3d src = cell.source.floor_centre_in_base_mm;
  const double heading = rad_to_deg_stepwise(std::atan2(above.y() - src.y(), above.x() - src.x()));
  tool.move_to(scoop_pose_with_lip_at(above, heading, 0.0, cell.scoop), 2.0);
  tool.hold(0.2);
  tool.tilt_to(tilt_deg, accel);
  tool.hold(hold_s);
  tool.tilt_to(0.0, return_accel_deg_per_s2);
  tool.hold(0.5);
}

}  // namespace granular::world
