#include "granular/adapters/egm_robot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "granular/adapters/motion_safety.hpp"
#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"

namespace granular::adapters {

EgmRobot::EgmRobot(egm::EgmClient& client, const motion::Primitives& primitives,
                   EgmRobotSettings settings)
    : client_(client), primitives_(primitives), settings_(std::move(settings)) {
  try {
    q_ = client_.read_feedback();
  } catch (const std::exception& e) {
    throw CellFault(std::string("robot: no EGM feedback: ") + e.what());
  }
  if (settings_.keepalive_period > Nanoseconds{0})
    client_.start_keepalive(settings_.keepalive_period, settings_.keepalive_mode);
}

EgmRobot::~EgmRobot() {
  if (settings_.keepalive_period > Nanoseconds{0}) client_.stop_keepalive();
}

void EgmRobot::run(const char* what,
                   const std::function<motion::Planned<motion::JointTrajectory>()>& plan) {
  if (const supervisor::Refusal refused = try_run(what, plan)) throw PlanningRefused(*refused);
}

supervisor::Refusal EgmRobot::try_run(
    const char* what, const std::function<motion::Planned<motion::JointTrajectory>()>& plan) {
  std::optional<motion::Planned<motion::JointTrajectory>> planned;
  try {
    planned.emplace(plan());
  } catch (const CellFault&) {
    throw;
  } catch (const std::exception& e) {  // the throwing primitives, UsageError
    return fmt::format("robot: cannot plan the {}: {}", what, e.what());
  }
  if (!*planned)
    return fmt::format("robot: cannot plan the {}: {}", what, planned->failure().reason);
  if ((**planned).empty()) return std::nullopt;
  // Safe operation: the keep-out boxes on the planned path, before anything is sent; then
  // the slower replay of the same path.
  if (const auto violation = keep_out_violation(primitives_.robot(), **planned, settings_.scooper,
                                                settings_.keep_out)) {
    ++keep_out_refusals_;
    return fmt::format("robot: refused the {}: {}", what, *violation);
  }
  const motion::JointTrajectory t = scale_speed(**planned, settings_.speed_scale);
  try {
    const egm::ExecuteResult r = client_.execute(t);
    q_ = t.back();
    (void)r;
  } catch (const Aborted&) {
    // Stopped on request: the arm stays where it is, not at the end of this motion.
    client_.hold_at_feedback();
    if (const auto h = client_.hold_reference()) q_ = *h;
    throw;
  } catch (const CellFault&) {
    if (const auto h = client_.hold_reference()) q_ = *h;
    throw;
  } catch (const std::exception& e) {
    if (const auto h = client_.hold_reference()) q_ = *h;
    throw CellFault(fmt::format("robot: the {} failed: {}", what, e.what()));
  }
  return std::nullopt;
}

namespace {
using PlannedTrajectory = motion::Planned<motion::JointTrajectory>;

/// Plans a floor stroke; when it cannot be planned (e.g. the scoop body would touch the
/// wall), pulls both ends toward the container centre (10 % per try, at most 8 tries) before
/// giving up with the last try's failure.
PlannedTrajectory plan_stroke(
    const std::function<PlannedTrajectory(Eigen::Vector2d, Eigen::Vector2d)>& plan,
    Eigen::Vector2d from, Eigen::Vector2d to) {
  // The scoop body (30 mm long) must stay clear of the wall at both ends of the stroke.
  constexpr double kMaxRadiusMm = 16.0;
  if (from.norm() > kMaxRadiusMm) from *= kMaxRadiusMm / from.norm();
  if (to.norm() > kMaxRadiusMm) to *= kMaxRadiusMm / to.norm();
  for (int attempt = 0;; ++attempt) {
    PlannedTrajectory t = plan(from, to);
    if (t || attempt >= 8) return t;
    from *= 0.9;
    to *= 0.9;
  }
}

bool rate_limited(const PlannedTrajectory& t) {
  return !t && t.failure().kind == motion::PlanFailureKind::kRateLimit;
}
}  // namespace

void EgmRobot::go_home() {
  run("move home", [&] { return primitives_.home(q_); });
}

void EgmRobot::stroke(const Stroke& s) {
  if (const supervisor::Refusal refused = try_stroke(s)) throw PlanningRefused(*refused);
}

void EgmRobot::scoop(const ScoopPath& p, ScoopDive dive) {
  if (const supervisor::Refusal refused = try_scoop(p, dive)) throw PlanningRefused(*refused);
}

void EgmRobot::pour(const PourParams& p) {
  if (const supervisor::Refusal refused = try_pour(p)) throw PlanningRefused(*refused);
}

supervisor::Refusal EgmRobot::try_stroke(const Stroke& s) {
  // host/motion chooses a plannable heel-first plough along the stroke (pitch, the scoop's
  // yaw about the vertical, reach); refused only if no candidate plans.
  return try_run("pile stroke", [&]() -> PlannedTrajectory {
    motion::Planned<motion::PileStrokePlan> plan =
        primitives_.try_pile_stroke(q_, {s.from.x_mm, s.from.y_mm}, {s.to.x_mm, s.to.y_mm});
    if (!plan) return plan.failure();
    return std::move(plan).value().trajectory;
  });
}

supervisor::Refusal EgmRobot::try_scoop(const ScoopPath& p, ScoopDive dive) {
  double pitch_deg = settings_.scoop_pitch_deg;
  if (dive == ScoopDive::keep_load) pitch_deg = settings_.rescoop_pitch_deg;
  if (dive == ScoopDive::pile) pitch_deg = settings_.pile_pitch_deg;
  return try_run("scoop", [&] {
    auto plan = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return primitives_.try_scoop(q_, a, b, pitch_deg);
    };
    const Eigen::Vector2d a{p.start.x_mm, p.start.y_mm}, b{p.end.x_mm, p.end.y_mm};
    PlannedTrajectory straight = plan_stroke(plan, a, b);
    if (!rate_limited(straight)) return straight;
    // Toward the arm's base the lip points along the arm and the wrist turns fast even at a
    // slower replay: the same path turned a little about the container's centre (the
    // nearest wall points on either side) before the scoop is refused with the first reason.
    for (const double turn_deg : settings_.scoop_turns_deg) {
      const Eigen::Rotation2Dd turn(deg_to_rad_stepwise(turn_deg));
      PlannedTrajectory turned = plan_stroke(plan, turn * a, turn * b);
      if (!rate_limited(turned)) return turned;
    }
    return straight;
  });
}

supervisor::Refusal EgmRobot::try_pour(const PourParams& p) {
  const auto& s = primitives_.settings();
  const double angle = std::clamp(p.angle_deg, s.pour_min_angle_deg, s.pour_max_angle_deg);
  const double accel = std::clamp(p.accel_factor, 0.1, 1.0);
  return try_run("bulk pour", [&] { return primitives_.bulk_pour(q_, angle, accel); });
}

void EgmRobot::tilt_and_hold(double tilt_deg, Nanoseconds hold) {
  motion::ShakeParams p;
  p.base_tilt_deg = tilt_deg;
  p.amplitude_deg = settings_.shake_amplitude_deg;
  p.frequency_hz = settings_.shake_frequency_hz;
  p.count = std::max(1, static_cast<int>(std::lround(std::chrono::duration<double>(hold).count() *
                                                     p.frequency_hz)));
  run("shake", [&] { return primitives_.shake(q_, p); });
}

void EgmRobot::hold(Nanoseconds d) {
  run("hold",
      [&] { return primitives_.level_and_hold(q_, std::chrono::duration<double>(d).count()); });
}

void EgmRobot::transfer_to_target() {
  run("transfer", [&] { return primitives_.transfer_and_empty(q_); });
  go_home();
}

void EgmRobot::empty_into_source() {
  run("empty into the source",
      [&] { return primitives_.bulk_pour(q_, settings_.empty_angle_deg, 1.0); });
  run("empty into the source",
      [&] { return primitives_.bulk_pour(q_, settings_.empty_angle_deg, 1.0); });
}

EgmRobotSettings cell_safety(EgmRobotSettings settings, const supervisor::CellConfig& cell) {
  settings.speed_scale = cell.robot.speed_scale;
  settings.keep_out = cell.keep_out;
  settings.scooper = cell.scooper;
  return settings;
}

motion::Primitives primitives_for(const supervisor::CellConfig& cell) {
  auto container = [](const supervisor::ContainerGeometry& k) {
    return motion::Container{
        Eigen::Vector3d(k.floor_centre_in_base_mm[0], k.floor_centre_in_base_mm[1],
                        k.floor_centre_in_base_mm[2]),
        k.inner_diameter_mm, k.wall_height_mm};
  };
  motion::CellGeometry g;
  g.source = container(cell.source);
  g.target = container(cell.target);
  // The tool is the cell's: its TCP and scoop dimensions come from the cell file's scooper
  // section (primitives.yaml's scoop section is only the default for code without a cell).
  g.scoop_tcp = motion::scoop_tcp(cell.scooper.tcp_offset_mm);
  motion::PrimitiveSettings settings =
      motion::PrimitiveSettings::load(motion::default_motion_data_dir() / "primitives.yaml");
  settings.scoop.floor_length_mm = cell.scooper.floor_length_mm;
  settings.scoop.floor_width_mm = cell.scooper.floor_width_mm;
  settings.scoop.wall_height_mm = cell.scooper.wall_height_mm;
  if (cell.robot.home_height_mm) settings.home_height_mm = *cell.robot.home_height_mm;
  try {
    return motion::Primitives(g, std::move(settings));
  } catch (const motion::PlanningError& e) {
    throw UsageError(
        fmt::format("cell {}: the motion primitives cannot be set up for its "
                    "geometry (containers, scooper): {}",
                    cell.name, e.what()));
  }
}

}  // namespace granular::adapters
