#pragma once
// Scripted scoop motions for calibration and tests: they compute scoop poses themselves
// and feed them to World::step every 4 ms, exactly as the simulated robot would. Nothing
// here reaches into the world's state.
#include <Eigen/Geometry>

#include "granular/common/clock.hpp"
#include "granular/world/world.hpp"

namespace granular::world {

/// Scoop frame pose in the base frame with the lip centre at `lip_in_base_mm`, the lip
/// pointing along `heading_deg` (about base z, 0 = base +x) and tilted lip-down by
/// `tilt_deg` (rotation about the scoop's +y).
Eigen::Isometry3d scoop_pose_with_lip_at(const Eigen::Vector3d& lip_in_base_mm, double heading_deg,
                                         double tilt_deg, const ScoopGeometry& scoop);

class ScriptedTool {
 public:
  /// Starts at `start_pose` at time `start`; steps the world every `period` and samples
  /// the scale every millisecond (as the board would).
  ScriptedTool(World& world, const Eigen::Isometry3d& start_pose,
               Nanoseconds start = Nanoseconds{0},
               Nanoseconds period = std::chrono::milliseconds(4));

  /// Moves to `pose` in duration_s (> 0) with a smooth (cosine) time profile: position
  /// linear, orientation by slerp.
  void move_to(const Eigen::Isometry3d& pose, double duration_s, double drive_0_1 = 0.0);
  /// Rotates about the scoop frame's +y (the tilt axis) to the absolute tilt `tilt_deg`
  /// with a trapezoidal speed profile: angular acceleration accel_deg_per_s2 (> 0), speed
  /// at most max_speed_deg_per_s (> 0; 90 as host/motion's pour).
  void tilt_to(double tilt_deg, double accel_deg_per_s2, double drive_0_1 = 0.0,
               double max_speed_deg_per_s = 90.0);
  /// Holds the pose for duration_s.
  void hold(double duration_s, double drive_0_1 = 0.0);

  [[nodiscard]] Nanoseconds now() const { return now_; }
  [[nodiscard]] const Eigen::Isometry3d& pose() const { return pose_; }
  /// The last raw scale sample.
  [[nodiscard]] std::int32_t last_counts() const { return last_counts_; }

 private:
  void tick(const Eigen::Isometry3d& pose, double drive);
  World& world_;
  Eigen::Isometry3d pose_;
  Nanoseconds now_, period_;
  std::int32_t last_counts_ = 0;
};

// ---- The calibration strokes (positions in the source container frame, mm) -------------

/// A straight scoop: approach above `start`, lower the lip to the floor at `pitch_deg`,
/// move the lip to `end` at speed_mm_per_s (lip first), lift 25 mm while levelling.
void scoop_stroke(ScriptedTool& tool, const WorldConfig& cell, const Eigen::Vector2d& start,
                  const Eigen::Vector2d& end, double pitch_deg = 25.0,
                  double speed_mm_per_s = 20.0);
/// A pile-building stroke: the same with the blade steep like a plough (pitch 85 deg),
/// lifting straight up at the end so the front stays as a pile.
void pile_stroke(ScriptedTool& tool, const WorldConfig& cell, const Eigen::Vector2d& start,
                 const Eigen::Vector2d& end, double speed_mm_per_s = 20.0);
/// Carries the (level) scoop to above the target container, tilts to tilt_deg at
/// accel_deg_per_s2, holds hold_s, returns level at return_accel_deg_per_s2, waits 0.5 s.
/// The defaults time it like host/motion's bulk pour (hold 1 s, return at 0.3 x 600).
void pour_into_target(ScriptedTool& tool, const WorldConfig& cell, double tilt_deg,
                      double accel_deg_per_s2, double hold_s = 1.0,
                      double return_accel_deg_per_s2 = 180.0);

}  // namespace granular::world
