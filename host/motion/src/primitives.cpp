#include "granular/motion/primitives.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"

namespace granular::motion {
namespace {

// A stroke or scoop that breaks the rate limits is replayed this much slower, up to this
// factor of its own duration.
constexpr double kStrokeSlowdown = 1.25;
constexpr double kStrokeMaxSlowdown = 2.0;

double wrap_deg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

Eigen::Matrix3d yaw_tilt(double yaw_deg, double tilt_deg) {
  return (Eigen::AngleAxisd(deg_to_rad(yaw_deg), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(deg_to_rad(tilt_deg), Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

/// yaw (about base z) and tilt (about the scoop's y) of a roll-free scoop orientation.
void decompose(const Eigen::Matrix3d& r, double& yaw_deg, double& tilt_deg, double& roll_error) {
  yaw_deg = rad_to_deg(std::atan2(-r(0, 1), r(1, 1)));
  const Eigen::Matrix3d m =
      Eigen::AngleAxisd(deg_to_rad(-yaw_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix() * r;
  tilt_deg = rad_to_deg(std::atan2(m(0, 2), m(0, 0)));
  roll_error =
      std::max({std::abs(m(1, 0)), std::abs(m(1, 2)), std::abs(m(0, 1)), std::abs(m(2, 1))});
}

void require(bool ok, const std::string& what) {
  if (!ok) throw UsageError(what);
}

/// The joints for a scoop pose nearest `near`, or why there are none (the reason prefixed
/// with `what`).
Planned<JointsDeg> try_ik(const Irb120& robot, const Eigen::Isometry3d& scoop_in_base,
                          const JointsDeg& near, const char* what) {
  Planned<JointsDeg> q = robot.try_inverse_scoop(scoop_in_base, near);
  if (q) return q;
  return PlanFailure{q.failure().kind, fmt::format("{}: {}", what, q.failure().reason)};
}

JointLimits combine(const JointLimits& positions, const JointLimits& rates) {
  JointLimits out = rates;
  out.min_deg = positions.min_deg;
  out.max_deg = positions.max_deg;
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------
StrokePrimitive::StrokePrimitive(const std::vector<PoseSample>& demo, const ScoopGeometry& scoop)
    : scoop_(scoop) {
  require(demo.size() >= 10, "stroke demonstration: fewer than 10 samples");
  const Eigen::Vector3d lip_local(scoop.lip_x_mm(), 0, 0);
  std::vector<Eigen::Vector3d> lips;
  std::vector<double> yaws, tilts;
  for (const auto& s : demo) {
    double yaw = 0, tilt = 0, roll = 0;
    decompose(s.pose.linear(), yaw, tilt, roll);
    require(roll < std::sin(deg_to_rad(2)),
            fmt::format("stroke demonstration: roll at t = {:.3f} s", s.t_s));
    lips.push_back(s.pose * lip_local);
    yaws.push_back(yaw);
    tilts.push_back(tilt);
  }
  for (double y : yaws)
    require(std::abs(wrap_deg(y - yaws.front())) < 2.0,
            "stroke demonstration: the yaw must stay constant");
  // Floor contact: the blade within 0.05 mm of its lowest demonstrated height (< 1 mm).
  double lowest = 1e9;
  for (const auto& l : lips) lowest = std::min(lowest, l.z());
  std::size_t first = lips.size(), last = 0;
  for (std::size_t k = 0; k < lips.size(); ++k)
    if (lowest < 1.0 && lips[k].z() < lowest + 0.05) {
      first = std::min(first, k);
      last = k;
    }
  require(first < lips.size() && last > first,
          "stroke demonstration: the blade never touches the floor (lip < 1 mm)");
  const double t0 = demo.front().t_s, span = demo.back().t_s - demo.front().t_s;
  contact_from_ = (demo[first].t_s - t0) / span;
  contact_to_ = (demo[last].t_s - t0) / span;
  demo_start_ = lips[first].head<2>();
  demo_end_ = lips[last].head<2>();
  const Eigen::Vector2d d = demo_end_ - demo_start_;
  require(d.norm() > 1.0, "stroke demonstration: the stroke along the floor is shorter than 1 mm");
  const double dir_deg = rad_to_deg(std::atan2(d.y(), d.x()));
  yaw_offset_deg_ = wrap_deg(yaws.front() - dir_deg);
  std::vector<double> contact(tilts.begin() + static_cast<long>(first),
                              tilts.begin() + static_cast<long>(last) + 1);
  std::nth_element(contact.begin(), contact.begin() + static_cast<long>(contact.size() / 2),
                   contact.end());
  demo_pitch_deg_ = contact[contact.size() / 2];
  require(std::abs(demo_pitch_deg_) > 1.0,
          "stroke demonstration: pitch during contact below 1 deg");
  const Eigen::Rotation2Dd to_stroke(deg_to_rad(-dir_deg));
  Demonstration dm;
  for (std::size_t k = 0; k < demo.size(); ++k) {
    const Eigen::Vector2d xy = to_stroke * (lips[k].head<2>() - demo_start_);
    Eigen::VectorXd row(4);
    row << xy.x(), xy.y(), lips[k].z(), tilts[k];
    dm.t_s.push_back(demo[k].t_s);
    dm.y.push_back(row);
  }
  try {
    dmp_ = Dmp::fit(dm);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("stroke demonstration: {}", e.what()));
  }
}

std::vector<Eigen::Isometry3d> StrokePrimitive::plan(const Eigen::Vector2d& start_mm,
                                                     const Eigen::Vector2d& end_mm,
                                                     double pitch_deg, double duration_s,
                                                     double min_lip_z_mm,
                                                     double extra_yaw_deg) const {
  const Eigen::Vector2d d = end_mm - start_mm;
  const double length = d.norm();
  if (!(length >= 1.0))
    throw UsageError(fmt::format("stroke shorter than 1 mm ({:.3f} mm)", length));
  const double demo_length = (demo_end_ - demo_start_).norm();
  const double stretch = length / demo_length;
  const double dir_deg = rad_to_deg(std::atan2(d.y(), d.x()));
  const double tau = duration_s > 0 ? duration_s : dmp_.demo_duration_s();
  Eigen::VectorXd y0 = dmp_.demo_start(), g = dmp_.demo_goal(), scale(4);
  y0[0] *= stretch;
  g[0] *= stretch;
  scale << stretch, 1.0, 1.0, pitch_deg / demo_pitch_deg_;
  const double demo_tilt_disp = dmp_.demo_goal()[3] - dmp_.demo_start()[3];
  if (std::abs(demo_tilt_disp) > 1e-3) {  // a tilt that changes overall scales with the pitch too
    y0[3] *= pitch_deg / demo_pitch_deg_;
    g[3] *= pitch_deg / demo_pitch_deg_;
  }
  const auto rows =
      dmp_.rollout(y0, g, tau, std::chrono::duration<double>(kEgmPeriod).count(), scale);
  const Eigen::Rotation2Dd to_container(deg_to_rad(dir_deg));
  const double yaw = dir_deg + yaw_offset_deg_ + extra_yaw_deg;
  std::vector<Eigen::Isometry3d> out;
  out.reserve(rows.size());
  // Contact: inside the demonstrated contact window the blade height error of the fit is
  // removed exactly; the correction fades out smoothly (min-jerk over 0.25 s) either side.
  const std::size_t n = rows.size() - 1;
  const auto first =
      static_cast<std::size_t>(std::ceil(contact_from_ * static_cast<double>(n) - 1e-9));
  const auto last =
      static_cast<std::size_t>(std::floor(contact_to_ * static_cast<double>(n) + 1e-9));
  const double dt = std::chrono::duration<double>(kEgmPeriod).count(), fade_s = 0.25;
  std::vector<double> correction(rows.size(), 0.0);
  for (std::size_t k = first; k <= last && k <= n; ++k) correction[k] = rows[k][2] - min_lip_z_mm;
  for (std::size_t k = 0; k < first && first <= n; ++k)
    correction[k] =
        correction[first] * (1 - min_jerk(static_cast<double>(first - k) * dt / fade_s));
  for (std::size_t k = last + 1; k <= n && last <= n; ++k)
    correction[k] = correction[last] * (1 - min_jerk(static_cast<double>(k - last) * dt / fade_s));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Eigen::VectorXd& r = rows[k];
    const Eigen::Vector2d xy = start_mm + to_container * Eigen::Vector2d(r[0], r[1]);
    const Eigen::Vector3d lip(xy.x(), xy.y(), std::max(r[2] - correction[k], min_lip_z_mm));
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = yaw_tilt(yaw, r[3]);
    pose.translation() = lip - pose.linear() * Eigen::Vector3d(scoop_.lip_x_mm(), 0, 0);
    out.push_back(pose);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
Primitives::Primitives(CellGeometry cell, PrimitiveSettings settings)
    : cell_(std::move(cell)),
      settings_(std::move(settings)),
      planner_(Irb120(combine(JointLimits{}, settings_.robot_limits), cell_.scoop_tcp),
               combine(JointLimits{}, settings_.move_limits), settings_.tool_free_space) {
  scoop_ = std::make_shared<StrokePrimitive>(load_pose_csv(settings_.scoop_demo), settings_.scoop);
  scrape_ =
      std::make_shared<StrokePrimitive>(load_pose_csv(settings_.scrape_demo), settings_.scoop);
  const Eigen::Vector3d home_origin =
      cell_.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, settings_.home_height_mm);
  home_ =
      try_ik(robot(), level_pose_in_base(home_origin, 0.0), JointsDeg{0, 0, 0, 0, 60, 0}, "home")
          .value_or_throw();
}

Primitives Primitives::load_default() {
  return Primitives(CellGeometry{},
                    PrimitiveSettings::load(default_motion_data_dir() / "primitives.yaml"));
}

Eigen::Isometry3d Primitives::source_to_base(const Eigen::Isometry3d& in_source) const {
  Eigen::Isometry3d t = in_source;
  t.translation() += cell_.source.floor_centre_in_base_mm;
  return t;
}

Eigen::Isometry3d Primitives::scoop_in_source(const JointsDeg& q) const {
  Eigen::Isometry3d t = robot().scoop_pose_in_base(q);
  t.translation() -= cell_.source.floor_centre_in_base_mm;
  return t;
}

Eigen::Isometry3d Primitives::level_pose_in_base(const Eigen::Vector3d& origin,
                                                 double yaw_deg) const {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = yaw_tilt(yaw_deg, 0);
  p.translation() = origin;
  return p;
}

void Primitives::check_container_clearance(const Eigen::Isometry3d& pose, const char* what) const {
  if (const auto touch = clearance_failure(pose, what)) throw_plan_failure(*touch);
}

std::optional<PlanFailure> Primitives::clearance_failure(const Eigen::Isometry3d& pose,
                                                         const char* what) const {
  const ScoopGeometry& g = settings_.scoop;
  const double hx = g.floor_length_mm / 2, hy = g.floor_width_mm / 2;
  const double r = cell_.source.inner_diameter_mm / 2 - settings_.wall_clearance_mm;
  for (double z : {0.0, g.wall_height_mm})
    for (double x : {-hx, hx})
      for (double y : {-hy, hy}) {
        const Eigen::Vector3d p = pose * Eigen::Vector3d(x, y, z);
        if (p.z() < cell_.source.wall_height_mm && p.head<2>().norm() > r)
          return PlanFailure{
              PlanFailureKind::kClearance,
              fmt::format("{}: the scoop would touch the source container's wall (corner at "
                          "({:.1f}, {:.1f}, {:.1f}) mm, usable radius {:.1f} mm)",
                          what, p.x(), p.y(), p.z(), r)};
        if (p.z() < settings_.lip_clearance_mm - 1e-6)
          return PlanFailure{
              PlanFailureKind::kClearance,
              fmt::format("{}: the scoop would go below the floor clearance ({:.3f} mm)", what,
                          p.z())};
      }
  return std::nullopt;
}

JointTrajectory Primitives::travel(const JointsDeg& from, const Eigen::Isometry3d& goal) const {
  return try_travel(from, goal).value_or_throw();
}

Planned<JointTrajectory> Primitives::try_travel(const JointsDeg& from,
                                                const Eigen::Isometry3d& goal) const {
  const Eigen::Isometry3d cur = robot().scoop_pose_in_base(from);
  const double transfer_z = transfer_z_mm();
  const double low_z = cell_.source.rim_z_in_base_mm() + 5.0;
  const double horizontal = (goal.translation() - cur.translation()).head<2>().norm();
  if (cur.translation().z() >= low_z && goal.translation().z() >= low_z && horizontal <= 80.0) {
    // A short move above the rim: straight. If the straight line cannot be followed (a big
    // turn of the scoop about the vertical can take the wrist through a configuration
    // change), go the long way below: up to the transfer height, a joint move, down.
    Planned<JointTrajectory> straight = planner_.try_linear_move(from, goal);
    if (straight) return straight;
  }
  JointTrajectory out(kEgmPeriod, {from});
  JointsDeg q = from;
  if (cur.translation().z() < transfer_z - 1e-6) {
    Eigen::Isometry3d up = cur;
    up.translation().z() = transfer_z;
    const Planned<JointTrajectory> rise =
        planner_.try_linear_move(q, up, &settings_.tool_in_container);
    if (!rise) return rise.failure();
    out.append(*rise);
    q = out.back();
  }
  Eigen::Isometry3d above = goal;
  above.translation().z() = std::max(goal.translation().z(), transfer_z);
  const Planned<JointsDeg> over = try_ik(robot(), above, q, "travel");
  if (!over) return over.failure();
  const Planned<JointTrajectory> across = planner_.try_joint_move(q, *over);
  if (!across) return across.failure();
  out.append(*across);
  q = out.back();
  if (goal.translation().z() < transfer_z - 1e-6) {
    const Planned<JointTrajectory> down = planner_.try_linear_move(q, goal);
    if (!down) return down.failure();
    out.append(*down);
  }
  return out;
}

double Primitives::transfer_z_mm() const {
  return std::max(cell_.source.rim_z_in_base_mm(), cell_.target.rim_z_in_base_mm()) +
         settings_.transfer_clearance_mm;
}

JointTrajectory Primitives::home(const JointsDeg& from) const {
  // Home is at or above the transfer height: out of a container first (straight up, as a
  // travel rises), then one joint move onto the exact home joints. A travel to the home pose
  // would end on the joints nearest `from`, and after a pour or a shake that had turned axis
  // 6 a full turn from home's the joint move unwinding it came after the travel: 6.7 s home
  // instead of 2.3 s. In one joint move the unwinding runs beside the other axes' travel.
  if (max_joint_distance_deg(from, home_) <= 1e-6) return JointTrajectory(kEgmPeriod, {from});
  const Eigen::Isometry3d cur = robot().scoop_pose_in_base(from);
  const double transfer_z = transfer_z_mm();
  JointTrajectory out(kEgmPeriod, {from});
  if (cur.translation().z() < transfer_z - 1e-6) {
    Eigen::Isometry3d up = cur;
    up.translation().z() = transfer_z;
    out.append(planner_.linear_move(from, up, &settings_.tool_in_container));
  }
  out.append(planner_.joint_move(out.back(), home_));
  return out;
}

JointTrajectory Primitives::approach(const JointsDeg& from, const Eigen::Vector2d& point_mm,
                                     double yaw_deg) const {
  require(point_mm.norm() <= cell_.source.inner_diameter_mm / 2,
          fmt::format("approach: point ({}, {}) mm is outside the source container", point_mm.x(),
                      point_mm.y()));
  const Eigen::Isometry3d hover = source_to_base(level_pose_in_base(
      Eigen::Vector3d(point_mm.x(), point_mm.y(), settings_.hover_height_mm), yaw_deg));
  return travel(from, hover);
}

Planned<JointTrajectory> Primitives::try_stroke(const StrokePrimitive& prim, const JointsDeg& from,
                                                const Eigen::Vector2d& start_mm,
                                                const Eigen::Vector2d& end_mm, double pitch_deg,
                                                double duration_s, const char* what,
                                                double extra_yaw_deg,
                                                double base_duration_s) const {
  if (base_duration_s <= 0.0) base_duration_s = duration_s;
  const std::vector<Eigen::Isometry3d> poses =
      prim.plan(start_mm, end_mm, pitch_deg, duration_s, settings_.lip_clearance_mm, extra_yaw_deg);
  for (const auto& p : poses)
    if (auto touch = clearance_failure(p, what)) return *std::move(touch);
  Planned<JointTrajectory> to_start = try_travel(from, source_to_base(poses.front()));
  if (!to_start) return to_start;
  JointTrajectory out = std::move(to_start).value();
  const double dt = std::chrono::duration<double>(kEgmPeriod).count();
  const double total = dt * static_cast<double>(poses.size() - 1);
  auto pose_at = [&](double t) {
    const auto k = std::min(poses.size() - 1, static_cast<std::size_t>(std::llround(t / dt)));
    return source_to_base(poses[k]);
  };
  out.mark(std::string(what) + ":stroke");
  const Planned<JointTrajectory> along = planner_.try_tool_path(out.back(), pose_at, total);
  if (!along) {
    // Some directions (toward the robot's base) turn the wrist fast at the demonstration's
    // pace: replay slower, up to twice the duration, before the path is refused.
    if (along.failure().kind != PlanFailureKind::kRateLimit ||
        duration_s * kStrokeSlowdown > kStrokeMaxSlowdown * base_duration_s)
      return along.failure();
    return try_stroke(prim, from, start_mm, end_mm, pitch_deg, duration_s * kStrokeSlowdown, what,
                      extra_yaw_deg, base_duration_s);
  }
  out.append(*along);
  out.mark(std::string(what) + ":lifted");
  // Up to hover height, level, over the end of the stroke.
  Eigen::Isometry3d last = poses.back();
  double yaw = 0, tilt = 0, roll = 0;
  decompose(last.linear(), yaw, tilt, roll);
  Eigen::Isometry3d hover = level_pose_in_base(
      Eigen::Vector3d(last.translation().x(), last.translation().y(),
                      std::max(settings_.hover_height_mm, last.translation().z())),
      yaw);
  const Planned<JointTrajectory> lift =
      planner_.try_linear_move(out.back(), source_to_base(hover), &settings_.tool_in_container);
  if (!lift) return lift.failure();
  out.append(*lift);
  return out;
}

JointTrajectory Primitives::scrape(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                   const Eigen::Vector2d& end_mm, double pitch_deg,
                                   double duration_s, double yaw_offset_deg) const {
  return try_scrape(from, start_mm, end_mm, pitch_deg, duration_s, yaw_offset_deg).value_or_throw();
}

Planned<JointTrajectory> Primitives::try_scrape(const JointsDeg& from,
                                                const Eigen::Vector2d& start_mm,
                                                const Eigen::Vector2d& end_mm, double pitch_deg,
                                                double duration_s, double yaw_offset_deg) const {
  require(pitch_deg >= 10 && pitch_deg <= 70,
          fmt::format("scrape: pitch {} deg outside 10..70", pitch_deg));
  require(std::abs(yaw_offset_deg) <= 60,
          fmt::format("scrape: yaw offset {} deg outside -60..60", yaw_offset_deg));
  return try_stroke(*scrape_, from, start_mm, end_mm, pitch_deg,
                    duration_s > 0 ? duration_s : settings_.scrape_duration_s, "scrape",
                    yaw_offset_deg);
}

PileStrokePlan Primitives::pile_stroke(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                       const Eigen::Vector2d& end_mm) const {
  return try_pile_stroke(from, start_mm, end_mm).value_or_throw();
}

Planned<PileStrokePlan> Primitives::try_pile_stroke(const JointsDeg& from,
                                                    const Eigen::Vector2d& start_mm,
                                                    const Eigen::Vector2d& end_mm) const {
  const PrimitiveSettings& s = settings_;
  auto clamp_radius = [&](const Eigen::Vector2d& p, double max_r) {
    const double r = p.norm();
    return r > max_r ? Eigen::Vector2d(p * (max_r / r)) : p;
  };
  const Eigen::Vector2d a = clamp_radius(start_mm, s.pile_start_max_radius_mm),
                        b = clamp_radius(end_mm, s.pile_max_radius_mm);
  require((b - a).norm() >= s.pile_min_length_mm,
          fmt::format("pile stroke: ({:.1f}, {:.1f}) -> ({:.1f}, {:.1f}) mm is shorter than {} mm "
                      "within radius {} mm",
                      start_mm.x(), start_mm.y(), end_mm.x(), end_mm.y(), s.pile_min_length_mm,
                      s.pile_max_radius_mm));
  // Which way to turn the scoop first: away from the arm's vertical plane through the
  // source (where the lip points along the arm, the wrist meets its singularity or limit).
  const double arm_deg = rad_to_deg(std::atan2(cell_.source.floor_centre_in_base_mm.y(),
                                               cell_.source.floor_centre_in_base_mm.x()));
  PileStrokePlan plan;
  std::string last_error = "no candidate";
  auto attempt = [&](const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, double turn) -> bool {
    const Eigen::Vector2d d = p1 - p0;
    if (d.norm() < s.pile_min_length_mm) return false;
    const double lip_deg = rad_to_deg(std::atan2(d.y(), d.x())) + scrape_->yaw_offset_deg();
    double rel = wrap_deg(lip_deg - arm_deg);  // lip relative to the arm's plane
    if (rel > 90) rel -= 180;
    if (rel <= -90) rel += 180;
    const double side = rel >= 0 ? 1.0 : -1.0;
    std::vector<double> yaws;
    for (double m : s.pile_yaw_offsets_deg) yaws.push_back(side * m);
    for (double m : s.pile_yaw_offsets_deg)
      if (m > 0) yaws.push_back(-side * m);
    for (double yaw : yaws)
      for (double pitch : s.pile_pitches_deg) {
        ++plan.attempts;
        Planned<JointTrajectory> t = try_scrape(from, p0, p1, pitch, 0, yaw);
        if (!t) {
          last_error = t.failure().reason;
          continue;
        }
        plan.trajectory = std::move(t).value();
        plan.start_mm = p0;
        plan.end_mm = p1;
        plan.pitch_deg = pitch;
        plan.yaw_offset_deg = yaw;
        plan.turn_deg = turn;
        return true;
      }
    return false;
  };
  std::vector<double> turns{0.0};
  for (double t : s.pile_turns_deg)
    if (t > 0) {
      turns.push_back(t);
      turns.push_back(-t);
    }
  for (double turn : turns) {
    // The start swung about the end point (the pile's place stays), kept inside the radius.
    const Eigen::Vector2d p0 = clamp_radius(b + Eigen::Rotation2Dd(deg_to_rad(turn)) * (a - b),
                                            s.pile_start_max_radius_mm);
    for (double f : s.pile_reach_fractions)
      if (attempt(p0, p0 + f * (b - p0), turn)) return plan;
  }
  return PlanFailure{
      PlanFailureKind::kNoCandidate,
      fmt::format("pile stroke ({:.1f}, {:.1f}) -> ({:.1f}, {:.1f}) mm: none of {} candidates "
                  "plans; last: {}",
                  start_mm.x(), start_mm.y(), end_mm.x(), end_mm.y(), plan.attempts, last_error)};
}

JointTrajectory Primitives::scoop(const JointsDeg& from, const Eigen::Vector2d& start_mm,
                                  const Eigen::Vector2d& end_mm, double pitch_deg,
                                  double duration_s) const {
  return try_scoop(from, start_mm, end_mm, pitch_deg, duration_s).value_or_throw();
}

Planned<JointTrajectory> Primitives::try_scoop(const JointsDeg& from,
                                               const Eigen::Vector2d& start_mm,
                                               const Eigen::Vector2d& end_mm, double pitch_deg,
                                               double duration_s) const {
  require(pitch_deg >= 5 && pitch_deg <= 60,
          fmt::format("scoop: pitch {} deg outside 5..60", pitch_deg));
  return try_stroke(*scoop_, from, start_mm, end_mm, pitch_deg,
                    duration_s > 0 ? duration_s : settings_.scoop_duration_s, "scoop", 0.0);
}

JointTrajectory Primitives::level_and_hold(const JointsDeg& from, double hold_s) const {
  if (hold_s < 0) hold_s = settings_.level_hold_s;
  require(hold_s <= 600, "level_and_hold: hold longer than 600 s");
  const Eigen::Isometry3d cur = robot().scoop_pose_in_base(from);
  double yaw = 0, tilt = 0, roll = 0;
  decompose(cur.linear(), yaw, tilt, roll);
  JointTrajectory out = planner_.linear_move(from, level_pose_in_base(cur.translation(), yaw),
                                             &settings_.tool_in_container);
  out.mark("level");
  out.append(planner_.hold(out.back(), hold_s));
  return out;
}

JointTrajectory Primitives::tilt_about_y(const JointsDeg& from, double to_tilt_deg, double speed,
                                         double accel, double jerk) const {
  const Eigen::Isometry3d cur = robot().scoop_pose_in_base(from);
  double yaw = 0, tilt0 = 0, roll = 0;
  decompose(cur.linear(), yaw, tilt0, roll);
  const double t =
      min_jerk_duration_s(to_tilt_deg - tilt0, speed, accel, jerk) / planner_.speed_override();
  if (t <= 0) return JointTrajectory(kEgmPeriod, {from});
  auto pose = [&, yaw, tilt0, t](double ts) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = yaw_tilt(yaw, tilt0 + min_jerk(ts / t) * (to_tilt_deg - tilt0));
    p.translation() = cur.translation();
    return p;
  };
  const double dt = std::chrono::duration<double>(kEgmPeriod).count();
  const double total = std::ceil(t / dt - 1e-9) * dt;
  return planner_.tool_path(
      from, [&](double ts) { return pose(ts * t / total); }, total);
}

JointTrajectory Primitives::bulk_pour(const JointsDeg& from, double joint_angle_deg,
                                      double accel_factor) const {
  const PrimitiveSettings& s = settings_;
  require(joint_angle_deg >= s.pour_min_angle_deg && joint_angle_deg <= s.pour_max_angle_deg,
          fmt::format("bulk_pour: joint angle {} deg outside {}..{}", joint_angle_deg,
                      s.pour_min_angle_deg, s.pour_max_angle_deg));
  require(accel_factor >= 0.1 && accel_factor <= 1.0,
          fmt::format("bulk_pour: acceleration factor {} outside 0.1..1", accel_factor));
  const Eigen::Isometry3d hover =
      source_to_base(level_pose_in_base(Eigen::Vector3d(0, 0, s.hover_height_mm), s.pour_yaw_deg));
  JointTrajectory out = travel(from, hover);
  out.mark("tilting");
  out.append(tilt_about_y(out.back(), joint_angle_deg, s.pour_max_tilt_speed_deg_per_s,
                          accel_factor * s.pour_max_tilt_accel_deg_per_s2,
                          accel_factor * s.pour_max_tilt_jerk_deg_per_s3));
  out.mark("tilted");
  out.append(planner_.hold(out.back(), s.pour_hold_s));
  out.mark("returning");
  const double f = s.pour_return_accel_factor;
  out.append(tilt_about_y(out.back(), 0.0, s.pour_max_tilt_speed_deg_per_s,
                          f * s.pour_max_tilt_accel_deg_per_s2,
                          f * s.pour_max_tilt_jerk_deg_per_s3));
  out.mark("level");
  return out;
}

JointTrajectory Primitives::shake(const JointsDeg& from, const ShakeParams& p) const {
  const PrimitiveSettings& s = settings_;
  require(p.amplitude_deg > 0 && p.amplitude_deg <= s.shake_max_amplitude_deg,
          fmt::format("shake: amplitude {} deg outside (0, {}]", p.amplitude_deg,
                      s.shake_max_amplitude_deg));
  require(p.frequency_hz > 0 && p.frequency_hz <= s.shake_max_frequency_hz,
          fmt::format("shake: frequency {} Hz outside (0, {}]", p.frequency_hz,
                      s.shake_max_frequency_hz));
  require(p.count >= 1 && p.count <= s.shake_max_count,
          fmt::format("shake: count {} outside 1..{}", p.count, s.shake_max_count));
  require(p.base_tilt_deg >= 0 && p.base_tilt_deg + p.amplitude_deg <= s.pour_max_angle_deg,
          fmt::format("shake: base tilt {} deg + amplitude must stay within 0..{}", p.base_tilt_deg,
                      s.pour_max_angle_deg));
  const double yaw = s.pour_yaw_deg;
  const Eigen::Isometry3d hover =
      source_to_base(level_pose_in_base(Eigen::Vector3d(0, 0, s.hover_height_mm), yaw));
  JointTrajectory out = travel(from, hover);
  const double f = s.pour_return_accel_factor;
  out.append(tilt_about_y(out.back(), p.base_tilt_deg, s.pour_max_tilt_speed_deg_per_s,
                          f * s.pour_max_tilt_accel_deg_per_s2,
                          f * s.pour_max_tilt_jerk_deg_per_s3));
  out.mark("shaking");
  const double period = 1.0 / p.frequency_hz, total = period * p.count;
  const double ramp = std::min(period, total / 2);
  const Eigen::Vector3d origin = robot().scoop_pose_in_base(out.back()).translation();
  auto pose = [&](double t) {
    const double env = std::min({1.0, min_jerk(t / ramp), min_jerk((total - t) / ramp)});
    Eigen::Isometry3d q = Eigen::Isometry3d::Identity();
    q.linear() = yaw_tilt(
        yaw, p.base_tilt_deg + p.amplitude_deg * env * std::sin(2 * pi * p.frequency_hz * t));
    q.translation() = origin;
    return q;
  };
  out.append(planner_.tool_path(out.back(), pose, total));
  out.mark("shaken");
  out.append(tilt_about_y(out.back(), 0.0, s.pour_max_tilt_speed_deg_per_s,
                          f * s.pour_max_tilt_accel_deg_per_s2,
                          f * s.pour_max_tilt_jerk_deg_per_s3));
  return out;
}

JointTrajectory Primitives::transfer_and_empty(const JointsDeg& from) const {
  const PrimitiveSettings& s = settings_;
  const Eigen::Vector3d above =
      cell_.target.floor_centre_in_base_mm +
      Eigen::Vector3d(0, 0, cell_.target.wall_height_mm + s.empty_height_above_rim_mm);
  JointTrajectory out = travel(from, level_pose_in_base(above, s.empty_yaw_deg));
  out.mark("over_target");
  const double f = s.pour_return_accel_factor;
  out.append(tilt_about_y(out.back(), s.empty_tilt_deg, s.pour_max_tilt_speed_deg_per_s,
                          f * s.pour_max_tilt_accel_deg_per_s2,
                          f * s.pour_max_tilt_jerk_deg_per_s3));
  out.mark("emptying");
  out.append(planner_.hold(out.back(), s.empty_hold_s));
  out.append(tilt_about_y(out.back(), 0.0, s.pour_max_tilt_speed_deg_per_s,
                          f * s.pour_max_tilt_accel_deg_per_s2,
                          f * s.pour_max_tilt_jerk_deg_per_s3));
  out.mark("emptied");
  return out;
}

}  // namespace granular::motion
