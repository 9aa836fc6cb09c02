#pragma once
// Safe-operation checks and shaping of every planned motion before it is sent to the robot:
// the speed scale (a slower replay of the same path) and the cell's keep-out boxes.
#include <optional>
#include <string>
#include <vector>

#include "granular/motion/irb120.hpp"
#include "granular/motion/trajectory.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace granular::adapters {

/// `t` replayed `speed_scale` times as fast (0.1..1: slower) on the same 4 ms period: the
/// same path through the same joints, every joint velocity times speed_scale and every
/// acceleration times speed_scale^2 (samples linearly interpolated in time; the first and
/// last samples kept exactly). 1 returns `t` unchanged. Throws std::invalid_argument for a
/// scale outside 0.1..1.
[[nodiscard]] motion::JointTrajectory scale_speed(const motion::JointTrajectory& t,
                                                  double speed_scale);

/// The tool's points that must stay out of the keep-out boxes at joints `q`, base frame mm:
/// the flange (tool0) origin, three points along the tool from the flange to the scoop
/// frame's origin, the scoop frame's origin and the four corners of the scoop's floor
/// (`floor_length_mm` x `floor_width_mm`) raised by its wall height.
[[nodiscard]] std::vector<Eigen::Vector3d> tool_points_in_base(
    const motion::Irb120& robot, const motion::JointsDeg& q,
    const supervisor::ScooperConfig& scooper);

/// The first keep-out violation of `t` (every sample), or nullopt: a message naming the box,
/// the point of the tool and where along the motion ("keep-out box camera_post: the scoop
/// floor corner would reach (412.0, 35.2, 180.4) mm at 1.23 s of the motion").
[[nodiscard]] std::optional<std::string> keep_out_violation(
    const motion::Irb120& robot, const motion::JointTrajectory& t,
    const supervisor::ScooperConfig& scooper, const std::vector<supervisor::KeepOutBox>& boxes);

}  // namespace granular::adapters
