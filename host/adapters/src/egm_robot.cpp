#include "granular/adapters/egm_robot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"

namespace granular::adapters {

EgmRobot::EgmRobot(egm::EgmClient& client, const motion::Primitives& primitives,
                   EgmRobotSettings settings)
    : client_(client), primitives_(primitives), settings_(settings) {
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

void EgmRobot::run(const char* what, const std::function<motion::JointTrajectory()>& plan) {
  motion::JointTrajectory t;
  try {
    t = plan();
  } catch (const CellFault&) {
    throw;
  } catch (const std::exception& e) {
    throw PlanningRefused(fmt::format("robot: cannot plan the {}: {}", what, e.what()));
  }
  if (t.empty()) return;
  try {
    const egm::ExecuteResult r = client_.execute(t);
    q_ = t.back();
    (void)r;
  } catch (const CellFault&) {
    if (const auto h = client_.hold_reference()) q_ = *h;
    throw;
  } catch (const std::exception& e) {
    if (const auto h = client_.hold_reference()) q_ = *h;
    throw CellFault(fmt::format("robot: the {} failed: {}", what, e.what()));
  }
}

namespace {
/// Plans a floor stroke; when the scoop body would touch the wall, pulls both ends toward
/// the container centre (10 % per try, at most 8 tries) before giving up.
motion::JointTrajectory plan_stroke(
    const std::function<motion::JointTrajectory(Eigen::Vector2d, Eigen::Vector2d)>& plan,
    Eigen::Vector2d from, Eigen::Vector2d to) {
  // The scoop body (30 mm long) must stay clear of the wall at both ends of the stroke.
  constexpr double kMaxRadiusMm = 16.0;
  if (from.norm() > kMaxRadiusMm) from *= kMaxRadiusMm / from.norm();
  if (to.norm() > kMaxRadiusMm) to *= kMaxRadiusMm / to.norm();
  for (int attempt = 0;; ++attempt) {
    try {
      return plan(from, to);
    } catch (const std::exception&) {
      if (attempt >= 8) throw;
      from *= 0.9;
      to *= 0.9;
    }
  }
}
}  // namespace

void EgmRobot::go_home() {
  run("move home", [&] { return primitives_.home(q_); });
}

void EgmRobot::stroke(const Stroke& s) {
  // host/motion chooses a plannable heel-first plough along the stroke (pitch, the scoop's
  // yaw about the vertical, reach); PlanningRefused only if no candidate plans.
  run("pile stroke", [&] {
    return primitives_.pile_stroke(q_, {s.from.x_mm, s.from.y_mm}, {s.to.x_mm, s.to.y_mm})
        .trajectory;
  });
}

void EgmRobot::scoop(const ScoopPath& p, ScoopDive dive) {
  const double pitch_deg =
      dive == ScoopDive::keep_load ? settings_.rescoop_pitch_deg : settings_.scoop_pitch_deg;
  run("scoop", [&] {
    auto plan = [&](Eigen::Vector2d a, Eigen::Vector2d b) {
      return primitives_.scoop(q_, a, b, pitch_deg);
    };
    const Eigen::Vector2d a{p.start.x_mm, p.start.y_mm}, b{p.end.x_mm, p.end.y_mm};
    try {
      return plan_stroke(plan, a, b);
    } catch (const motion::RateLimitError&) {
      // Toward the arm's base the lip points along the arm and the wrist turns fast even
      // at a slower replay: the same path turned a little about the container's centre
      // (the nearest wall points on either side) before the scoop is refused.
      for (const double turn_deg : settings_.scoop_turns_deg) {
        const Eigen::Rotation2Dd turn(deg_to_rad_stepwise(turn_deg));
        try {
          return plan_stroke(plan, turn * a, turn * b);
        } catch (const motion::RateLimitError&) {
        }
      }
      throw;
    }
  });
}

void EgmRobot::pour(const PourParams& p) {
  const auto& s = primitives_.settings();
  const double angle = std::clamp(p.angle_deg, s.pour_min_angle_deg, s.pour_max_angle_deg);
  const double accel = std::clamp(p.accel_factor, 0.1, 1.0);
  run("bulk pour", [&] { return primitives_.bulk_pour(q_, angle, accel); });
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

}  // namespace granular::adapters
