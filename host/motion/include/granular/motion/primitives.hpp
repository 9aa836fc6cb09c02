#pragma once
// Motion primitives of the dispensing method, planned in the SOURCE container's frame
// (origin at the centre of its inner floor, axes parallel to the base; mm) and returned as
// joint trajectories sampled at the EGM period with their duration known in advance.
//
// Every primitive starts from the joints the robot is at (`from`) and first travels to
// its start pose safely: out of a container vertically, across at the transfer height by
// a joint move, down by a straight line. Everything a careful operator would set (speeds,
// heights, hold times, the default scoop and scrape demonstrations) comes from data files
// (host/motion/data/primitives.yaml and the demonstration CSVs), not from code.
//
// Scoop (paper Fig. 6) and scrape (pile building) are learned from demonstration: the CSV
// of timestamped scoop poses is reduced to the lip (blade) point in the stroke's frame and
// the pitch, fitted to a DMP (dmp.hpp), and replayed for any stroke start/end, pitch and
// duration. The blade is never planned below `lip_clearance_mm` above the floor.
#include <Eigen/Geometry>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granular/motion/dmp.hpp"
#include "granular/motion/irb120.hpp"
#include "granular/motion/planned.hpp"
#include "granular/motion/trajectory.hpp"

namespace granular::motion {

/// A container: floor centre in the base frame (mm), inner diameter and wall height.
struct Container {
  Eigen::Vector3d floor_centre_in_base_mm{400, 0, 100};
  double inner_diameter_mm = 65;
  double wall_height_mm = 30;
  [[nodiscard]] double rim_z_in_base_mm() const {
    return floor_centre_in_base_mm.z() + wall_height_mm;
  }
};

/// The cell layout the primitives need (defaults: docs/conventions.md).
struct CellGeometry {
  Container source{{400, 0, 100}, 65, 30};
  Container target{{300, 220, 100}, 50, 40};
  /// The scoop frame in tool0 (the tool the arm carries): scoop_tcp(offset) of irb120.hpp.
  Eigen::Isometry3d scoop_tcp = default_scoop_tcp();
};

/// Scoop dimensions (scoop frame: origin at the floor centre, lip at +x).
struct ScoopGeometry {
  double floor_length_mm = 30;
  double floor_width_mm = 18;
  double wall_height_mm = 8;
  [[nodiscard]] double lip_x_mm() const { return floor_length_mm / 2; }
};

/// Everything loaded from primitives.yaml (see the comments there for units and meaning).
struct PrimitiveSettings {
  ScoopGeometry scoop;
  JointLimits robot_limits;    // what the controller permits; every trajectory is checked
  JointLimits move_limits;     // rates joint moves are timed with
  ToolLimits tool_free_space;  // straight moves outside the containers
  ToolLimits tool_in_container;
  double hover_height_mm = 45;        // scoop floor above the source floor when hovering
  double transfer_clearance_mm = 40;  // above the highest rim while travelling
  double home_height_mm = 80;         // scoop floor above the source floor at home
  double lip_clearance_mm = 0.15;     // blade above the container floor while scraping
  double wall_clearance_mm = 1.0;     // scoop body from the inner wall
  double pour_max_tilt_speed_deg_per_s = 90;
  double pour_max_tilt_accel_deg_per_s2 = 600;  // at acceleration factor 1
  double pour_max_tilt_jerk_deg_per_s3 = 6000;  // at acceleration factor 1
  double pour_hold_s = 1.0;
  double pour_return_accel_factor = 0.3;
  double pour_min_angle_deg = 30, pour_max_angle_deg = 80;
  double pour_yaw_deg = -90;  // scoop yaw (lip direction, base frame) for pour and shake
  double shake_max_amplitude_deg = 8, shake_max_frequency_hz = 6;
  int shake_max_count = 50;
  double empty_tilt_deg = 115, empty_yaw_deg = -90, empty_hold_s = 2.0,
         empty_height_above_rim_mm = 30;
  double level_hold_s = 1.0;
  // pile_stroke(): candidate pitches, yaw offset magnitudes (from heel first), reach
  // fractions, turns about the end point, the largest blade radius, the shortest stroke.
  std::vector<double> pile_pitches_deg{65, 50}, pile_yaw_offsets_deg{0, 20, 40, 60},
      pile_reach_fractions{1.0, 0.7, 0.45}, pile_turns_deg{30, 60};
  double pile_max_radius_mm = 16, pile_start_max_radius_mm = 28, pile_min_length_mm = 5;
  std::filesystem::path scoop_demo, scrape_demo;  // absolute after loading
  // How long a scoop and a scrape (pile stroke) take when the caller gives no duration; 0:
  // the demonstration's own duration. The DMP replays the demonstrated shape in this time.
  double scoop_duration_s = 0, scrape_duration_s = 0;

  /// Loads and validates a settings file; relative demo paths are taken relative to it.
  /// Throws granular::UsageError naming the key for a missing/invalid value.
  static PrimitiveSettings load(const std::filesystem::path& yaml_file);
};

/// The folder with primitives.yaml: $GRANULAR_MOTION_DATA if set, else
/// data_directory()/motion (host/common: found relative to the running executable).
[[nodiscard]] std::filesystem::path default_motion_data_dir();

/// A scoop pose in the CSV demonstration format: t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz (scoop
/// frame in the source container frame). Throws UsageError with the line number.
struct PoseSample {
  double t_s;
  Eigen::Isometry3d pose;
};
[[nodiscard]] std::vector<PoseSample> load_pose_csv(const std::filesystem::path& csv);
void write_pose_csv(const std::filesystem::path& csv, const std::vector<PoseSample>& samples);

/// A stroke primitive learned from one demonstration. The demonstration must keep roll 0
/// and a constant yaw, and touch the floor (lowest lip height below 1 mm; contact = within
/// 0.05 mm of it) along a straight stroke.
class StrokePrimitive {
 public:
  /// Throws UsageError if the demonstration is unusable (no floor contact, yaw varies).
  StrokePrimitive(const std::vector<PoseSample>& demo, const ScoopGeometry& scoop);

  /// Container-frame scoop poses at the EGM period for a stroke whose blade touches down at
  /// `start_mm` and leaves the floor at `end_mm`, at `pitch_deg` during contact, lasting
  /// `duration_s` (<= 0: the demonstration's duration). The demonstration itself is
  /// reproduced with its own start/end/pitch/duration. The blade is never below
  /// `min_lip_z_mm` above the floor, and rides exactly at it while the demonstration was in
  /// contact (the demonstrated floor contact is a constraint, not something to approximate).
  /// `extra_yaw_deg` turns the scoop about the vertical through the lip's centre, on top of
  /// the demonstrated yaw relative to the stroke direction (the blade's centre still follows
  /// the same floor path). Throws UsageError for a stroke shorter than 1 mm.
  [[nodiscard]] std::vector<Eigen::Isometry3d> plan(const Eigen::Vector2d& start_mm,
                                                    const Eigen::Vector2d& end_mm, double pitch_deg,
                                                    double duration_s, double min_lip_z_mm,
                                                    double extra_yaw_deg = 0.0) const;

  [[nodiscard]] double demo_duration_s() const { return dmp_.demo_duration_s(); }
  [[nodiscard]] double demo_pitch_deg() const { return demo_pitch_deg_; }
  [[nodiscard]] const Eigen::Vector2d& demo_start_mm() const { return demo_start_; }
  [[nodiscard]] const Eigen::Vector2d& demo_end_mm() const { return demo_end_; }
  /// Scoop yaw relative to the stroke direction (0: lip leads; 180: heel leads).
  [[nodiscard]] double yaw_offset_deg() const { return yaw_offset_deg_; }

 private:
  ScoopGeometry scoop_;
  Dmp dmp_;  // dims: lip x, y, z in the stroke frame (mm), pitch (deg)
  Eigen::Vector2d demo_start_, demo_end_;
  double demo_pitch_deg_ = 0, yaw_offset_deg_ = 0;
  double contact_from_ = 0, contact_to_ = 0;  // demonstrated contact, fraction of the duration
};

/// Parameters of the fine-tune shake.
struct ShakeParams {
  double amplitude_deg = 2;  // tilt oscillation amplitude
  double frequency_hz = 3;
  int count = 5;              // full cycles
  double base_tilt_deg = 20;  // oscillation centre
};

/// A pile-building stroke as Primitives::pile_stroke() realised it.
struct PileStrokePlan {
  JointTrajectory trajectory;
  Eigen::Vector2d start_mm{0, 0}, end_mm{0, 0};  ///< the blade centre's floor path (source frame)
  double pitch_deg = 0;
  double yaw_offset_deg = 0;  ///< scoop turned about the vertical from heel first
  double turn_deg = 0;        ///< stroke direction turned about the requested end point
  int attempts = 0;           ///< candidates planned until this one
};

class Primitives {
 public:
  /// Throws UsageError for invalid settings or demonstrations, PlanningError if home is
  /// unreachable.
  Primitives(CellGeometry cell, PrimitiveSettings settings);
  /// Default cell geometry and the settings in default_motion_data_dir().
  static Primitives load_default();

  [[nodiscard]] const Irb120& robot() const { return planner_.robot(); }
  [[nodiscard]] const TrajectoryPlanner& planner() const { return planner_; }
  [[nodiscard]] const CellGeometry& cell() const { return cell_; }
  /// Moves the target container (the next position of a rack): transfers travel to and empty
  /// into `target` from now on. Nothing else depends on it.
  void set_target(const Container& target) { cell_.target = target; }
  [[nodiscard]] const PrimitiveSettings& settings() const { return settings_; }
  [[nodiscard]] const StrokePrimitive& scoop_demo() const { return *scoop_; }
  [[nodiscard]] const StrokePrimitive& scrape_demo() const { return *scrape_; }
  /// Home joints: scoop level `home_height_mm` above the source centre, lip along +x.
  [[nodiscard]] const JointsDeg& home_joints() const { return home_; }

  /// Source-container-frame pose to base frame and back.
  [[nodiscard]] Eigen::Isometry3d source_to_base(const Eigen::Isometry3d& in_source) const;
  /// Scoop pose in the source container frame for joints q.
  [[nodiscard]] Eigen::Isometry3d scoop_in_source(const JointsDeg& q) const;

  // All primitives throw PlanningError (unreachable, limit, container clearance) or
  // UsageError (parameter outside its documented range). The ones that searches try with
  // several candidates (scrape, pile_stroke, scoop) have a try_* form that returns the plan
  // or the PlanFailure (planned.hpp) instead of throwing it; it still throws UsageError for a
  // parameter outside its range. The throwing forms are try_*(...).value_or_throw().
  /// Home (joint move, via the transfer height when inside a container).
  [[nodiscard]] JointTrajectory home(const JointsDeg& from) const;
  /// Hover: scoop level `hover_height_mm` above `point_mm` of the source, lip along yaw_deg.
  [[nodiscard]] JointTrajectory approach(const JointsDeg& from,
                                         const Eigen::Vector2d& point_mm = {0, 0},
                                         double yaw_deg = 0) const;
  /// Pile-building stroke: the blade touches down at start_mm, rides lip_clearance_mm
  /// above the floor at pitch_deg (10..70) to end_mm, lifts back to hover height. The
  /// scoop's yaw is the demonstration's (heel first) turned by yaw_offset_deg (-60..60).
  [[nodiscard]] JointTrajectory scrape(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                       const Eigen::Vector2d& end_mm, double pitch_deg,
                                       double duration_s = 0, double yaw_offset_deg = 0) const;
  /// scrape() without exceptions for planning failures (kClearance, an IK kind, kRateLimit
  /// after the slower replays, ...).
  [[nodiscard]] Planned<JointTrajectory> try_scrape(const JointsDeg& from,
                                                    const Eigen::Vector2d& start_mm,
                                                    const Eigen::Vector2d& end_mm, double pitch_deg,
                                                    double duration_s = 0,
                                                    double yaw_offset_deg = 0) const;
  /// A pile-building stroke the arm can execute that pushes material from start_mm toward
  /// end_mm (perception's stroke, source frame). The start is first pulled radially to
  /// pile_start_max_radius_mm, the end to pile_max_radius_mm (where the pile forms; the
  /// scoop body leads there, heel first, so it must stay clear of the wall). Candidates, in order,
  /// until one plans: each reach fraction (the end pulled back toward the start), each yaw offset
  /// (the side that turns the lip away from the arm's vertical plane through the source first, then
  /// the other) and each pitch; then the same with the stroke turned about its end point by +/-
  /// each turn. Physically every candidate is a heel-first plough along (part of) the requested
  /// segment; the turned ones sweep a neighbouring segment. Throws PlanningError (naming
  /// the last reason) when no candidate plans, UsageError for a stroke shorter than
  /// pile_min_length_mm after clamping.
  [[nodiscard]] PileStrokePlan pile_stroke(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                           const Eigen::Vector2d& end_mm) const;
  /// pile_stroke() without exceptions when no candidate plans: PlanFailure kNoCandidate
  /// naming the last candidate's reason. Throws UsageError as pile_stroke() does.
  [[nodiscard]] Planned<PileStrokePlan> try_pile_stroke(const JointsDeg& from,
                                                        const Eigen::Vector2d& start_mm,
                                                        const Eigen::Vector2d& end_mm) const;
  /// Scoop (Fig. 6): approach, scrape along the bottom from start_mm to end_mm at
  /// pitch_deg (5..60), lift level to hover height. A scoop that breaks the rate limits is
  /// replayed 1.25x slower, up to twice its duration, before it fails with RateLimitError.
  [[nodiscard]] JointTrajectory scoop(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                      const Eigen::Vector2d& end_mm, double pitch_deg,
                                      double duration_s = 0) const;
  /// scoop() without exceptions for planning failures: kRateLimit when even the slowest
  /// replay breaks the rate limits (the same path turned a little may plan), kClearance, an
  /// IK kind, ... Throws UsageError for a pitch outside 5..60 or a stroke shorter than 1 mm.
  [[nodiscard]] Planned<JointTrajectory> try_scoop(const JointsDeg& from,
                                                   const Eigen::Vector2d& start_mm,
                                                   const Eigen::Vector2d& end_mm, double pitch_deg,
                                                   double duration_s = 0) const;
  /// Turn the scoop level where it is and hold still for hold_s (< 0: level_hold_s).
  [[nodiscard]] JointTrajectory level_and_hold(const JointsDeg& from, double hold_s = -1) const;
  /// Bulk pour over the source: hover at its centre, lip along pour_yaw_deg, tilt about
  /// the scoop's +y to joint_angle_deg (pour_min..max_angle_deg) with the tilt acceleration
  /// accel_factor (0.1..1) x pour_max_tilt_accel, hold pour_hold_s, return level.
  /// Marks: "tilted", "returning".
  [[nodiscard]] JointTrajectory bulk_pour(const JointsDeg& from, double joint_angle_deg,
                                          double accel_factor) const;
  /// Fine-tune shake over the source: tilt to base_tilt, oscillate (smooth envelope), level.
  [[nodiscard]] JointTrajectory shake(const JointsDeg& from, const ShakeParams& p) const;
  /// Travel to the target container, tilt to empty_tilt_deg, hold, return level above it.
  [[nodiscard]] JointTrajectory transfer_and_empty(const JointsDeg& from) const;

  /// Throws PlanningError if the scoop body (floor corners and wall tops) at pose (source
  /// frame) would touch a container: below its rim but outside its inner radius less the
  /// clearance, or the blade below lip_clearance_mm - 1e-6 above the floor.
  void check_container_clearance(const Eigen::Isometry3d& scoop_in_source, const char* what) const;
  /// check_container_clearance() without exceptions: nullopt when clear, else kClearance
  /// with the message it would throw.
  [[nodiscard]] std::optional<PlanFailure> clearance_failure(
      const Eigen::Isometry3d& scoop_in_source, const char* what) const;

 private:
  /// Safe travel from `from` to a base-frame scoop pose; returns the trajectory. Above the
  /// rims and within 80 mm: a straight move if it can be followed, else (and otherwise) up
  /// to the transfer height, a joint move, and straight down.
  [[nodiscard]] JointTrajectory travel(const JointsDeg& from,
                                       const Eigen::Isometry3d& goal_in_base) const;
  [[nodiscard]] Planned<JointTrajectory> try_travel(const JointsDeg& from,
                                                    const Eigen::Isometry3d& goal_in_base) const;
  /// A learned stroke: travel to its start, the stroke, up to hover height. Replayed
  /// kStrokeSlowdown slower while only the rate limits fail, up to twice base_duration_s.
  [[nodiscard]] Planned<JointTrajectory> try_stroke(
      const StrokePrimitive& prim, const JointsDeg& from, const Eigen::Vector2d& start_mm,
      const Eigen::Vector2d& end_mm, double pitch_deg, double duration_s, const char* what,
      double extra_yaw_deg, double base_duration_s = 0.0) const;
  [[nodiscard]] JointTrajectory tilt_about_y(const JointsDeg& from, double to_tilt_deg,
                                             double speed, double accel, double jerk) const;
  [[nodiscard]] Eigen::Isometry3d level_pose_in_base(const Eigen::Vector3d& origin_in_base,
                                                     double yaw_deg) const;
  /// The height travels between the containers rise to: the highest rim plus the clearance.
  [[nodiscard]] double transfer_z_mm() const;

  CellGeometry cell_;
  PrimitiveSettings settings_;
  TrajectoryPlanner planner_;
  std::shared_ptr<const StrokePrimitive> scoop_, scrape_;
  JointsDeg home_{};
};

}  // namespace granular::motion
