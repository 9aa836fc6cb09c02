#include "granular/motion/cli.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "granular/common/angles.hpp"
#include "granular/common/errors.hpp"
#include "granular/motion/primitives.hpp"

namespace granular::motion {
namespace {

nlohmann::json pose_json(const Eigen::Isometry3d& p) {
  const Eigen::Quaterniond q(p.linear());
  const Eigen::Vector3d zyx = p.linear().eulerAngles(2, 1, 0).unaryExpr(&rad_to_deg_stepwise);
  return {{"position_mm", {p.translation().x(), p.translation().y(), p.translation().z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"euler_zyx_deg", {zyx.x(), zyx.y(), zyx.z()}}};
}

JointsDeg to_joints(const std::vector<double>& v, const char* what) {
  if (v.size() != 6) throw UsageError(fmt::format("{}: expected 6 joint angles in degrees", what));
  JointsDeg q{};
  std::copy(v.begin(), v.end(), q.begin());
  return q;
}

Eigen::Vector2d to_point(const std::vector<double>& v, const char* what) {
  if (v.size() != 2)
    throw UsageError(fmt::format("{}: expected X Y in mm (source container frame)", what));
  return {v[0], v[1]};
}

struct PlanOptions {
  std::string name;
  std::vector<double> from, start, end, point{0, 0};
  bool pitch_given = false;
  double pitch_deg = 25, angle_deg = 50, accel_factor = 0.5, hold_s = -1, duration_s = 0,
         yaw_deg = 0;
  ShakeParams shake;
};

void run_plan(const PlanOptions& o) {
  const Primitives prims = Primitives::load_default();
  const JointsDeg from = o.from.empty() ? prims.home_joints() : to_joints(o.from, "--from");
  JointTrajectory t;
  try {
    if (o.name == "home")
      t = prims.home(from);
    else if (o.name == "approach")
      t = prims.approach(from, to_point(o.point, "--point"), o.yaw_deg);
    else if (o.name == "scrape" || o.name == "scoop") {
      // Defaults: the demonstration's own stroke and pitch.
      const StrokePrimitive& demo = o.name == "scoop" ? prims.scoop_demo() : prims.scrape_demo();
      const Eigen::Vector2d a =
          o.start.empty() ? demo.demo_start_mm() : to_point(o.start, "--start");
      const Eigen::Vector2d b = o.end.empty() ? demo.demo_end_mm() : to_point(o.end, "--end");
      const double pitch = o.pitch_given ? o.pitch_deg : demo.demo_pitch_deg();
      t = o.name == "scoop" ? prims.scoop(from, a, b, pitch, o.duration_s)
                            : prims.scrape(from, a, b, pitch, o.duration_s);
    } else if (o.name == "level")
      t = prims.level_and_hold(from, o.hold_s);
    else if (o.name == "pour")
      t = prims.bulk_pour(from, o.angle_deg, o.accel_factor);
    else if (o.name == "shake")
      t = prims.shake(from, o.shake);
    else if (o.name == "transfer")
      t = prims.transfer_and_empty(from);
    else
      throw UsageError(fmt::format(
          "unknown primitive '{}' (home, approach, scrape, scoop, level, pour, shake, transfer)",
          o.name));
  } catch (const PlanningError& e) {
    throw UsageError(fmt::format("cannot plan {}: {}", o.name, e.what()));
  }
  std::printf("# primitive %s: %zu samples every %.0f ms, planned duration %.3f s\n",
              o.name.c_str(), t.size(),
              std::chrono::duration<double, std::milli>(t.period()).count(), t.duration_s());
  for (const auto& m : t.marks())
    std::printf("# mark %s at t = %.3f s\n", m.name.c_str(), static_cast<double>(m.index) * 0.004);
  std::printf("t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n");
  for (std::size_t k = 0; k < t.size(); ++k) {
    const auto& q = t.samples()[k];
    std::printf("%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", static_cast<double>(k) * 0.004, q[0], q[1],
                q[2], q[3], q[4], q[5]);
  }
  std::printf("# duration_s,%.3f\n", t.duration_s());
}

}  // namespace

void add_motion_commands(CLI::App& app) {
  CLI::App* robot =
      app.add_subcommand("robot", "IRB120 kinematics and motion primitives (inspection)");
  robot->require_subcommand(1);

  auto joints = std::make_shared<std::vector<double>>();
  CLI::App* fk = robot->add_subcommand(
      "fk", "Forward kinematics: tool0 and scoop poses in the base frame (JSON)");
  fk->add_option("joints", *joints, "J1..J6 in degrees")->required()->expected(6);
  fk->callback([joints] {
    const Irb120 r;
    const JointsDeg q = to_joints(*joints, "fk");
    nlohmann::json j = {{"joints_deg", q},
                        {"within_limits", r.limits().within(q)},
                        {"tool0_in_base", pose_json(r.forward(q))},
                        {"scoop_in_base", pose_json(r.scoop_pose_in_base(q))}};
    std::puts(j.dump(2).c_str());
  });

  struct IkArgs {
    std::vector<double> xyz, quat, zyx, near;
    bool scoop = false;
  };
  auto ika = std::make_shared<IkArgs>();
  CLI::App* ik = robot->add_subcommand(
      "ik", "Inverse kinematics of a tool0 (or --scoop) pose in the base frame (JSON)");
  ik->add_option("position", ika->xyz, "X Y Z in mm")->required()->expected(3);
  ik->add_option("--quat", ika->quat, "orientation quaternion W X Y Z")->expected(4);
  ik->add_option("--zyx-deg", ika->zyx, "orientation as ZYX Euler angles RZ RY RX in degrees")
      ->expected(3);
  ik->add_flag("--scoop", ika->scoop, "the pose is the scoop frame's (default: tool0)");
  ik->add_option("--near", ika->near, "current joints J1..J6 (default: home-like 0 0 0 0 60 0)")
      ->expected(6);
  ik->callback([ika] {
    const Irb120 r;
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(ika->xyz[0], ika->xyz[1], ika->xyz[2]);
    if (!ika->quat.empty() && !ika->zyx.empty())
      throw UsageError("ik: give --quat or --zyx-deg, not both");
    if (!ika->quat.empty()) {
      Eigen::Quaterniond q(ika->quat[0], ika->quat[1], ika->quat[2], ika->quat[3]);
      if (q.norm() < 1e-9) throw UsageError("ik: zero quaternion");
      p.linear() = q.normalized().toRotationMatrix();
    } else if (!ika->zyx.empty()) {
      p.linear() = (Eigen::AngleAxisd(deg_to_rad(ika->zyx[0]), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(deg_to_rad(ika->zyx[1]), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(deg_to_rad(ika->zyx[2]), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    } else if (ika->scoop) {
      // level scoop, lip along +x: identity
    } else {
      p.linear() = Eigen::AngleAxisd(pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
    }
    const JointsDeg near =
        ika->near.empty() ? JointsDeg{0, 0, 0, 0, 60, 0} : to_joints(ika->near, "--near");
    const Eigen::Isometry3d tool0 = ika->scoop ? p * r.tcp().inverse() : p;
    nlohmann::json j;
    j["tool0_in_base"] = pose_json(tool0);
    try {
      j["solutions_deg"] = r.inverse_all(tool0);
      j["nearest_deg"] = r.inverse(tool0, near);
    } catch (const KinematicsError& e) {
      throw UsageError(fmt::format("ik: {}", e.what()));
    }
    std::puts(j.dump(2).c_str());
  });

  CLI::App* prim = robot->add_subcommand("primitive", "Motion primitives");
  prim->require_subcommand(1);
  auto o = std::make_shared<PlanOptions>();
  CLI::App* plan = prim->add_subcommand(
      "plan", "Plan a primitive from --from (default home); CSV of the joint trajectory");
  plan->add_option("name", o->name, "home|approach|scrape|scoop|level|pour|shake|transfer")
      ->required();
  plan->add_option("--from", o->from, "start joints J1..J6 in degrees")->expected(6);
  plan->add_option("--point", o->point, "approach: X Y in the source frame, mm")->expected(2);
  plan->add_option("--yaw-deg", o->yaw_deg, "approach: scoop yaw");
  plan->add_option("--start", o->start, "scrape/scoop: blade touch-down X Y, mm (source frame)")
      ->expected(2);
  plan->add_option("--end", o->end, "scrape/scoop: blade lift-off X Y, mm")->expected(2);
  plan->add_option_function<double>(
      "--pitch-deg",
      [o](double v) {
        o->pitch_deg = v;
        o->pitch_given = true;
      },
      "scrape/scoop: pitch during contact (default: the demonstration's)");
  plan->add_option("--duration-s", o->duration_s,
                   "scrape/scoop: stroke duration (default: the demonstration's)");
  plan->add_option("--angle-deg", o->angle_deg, "pour: tilt (joint angle) 30..80");
  plan->add_option("--accel-factor", o->accel_factor, "pour: acceleration factor 0.1..1");
  plan->add_option("--hold-s", o->hold_s, "level: hold time");
  plan->add_option("--amplitude-deg", o->shake.amplitude_deg, "shake amplitude");
  plan->add_option("--frequency-hz", o->shake.frequency_hz, "shake frequency");
  plan->add_option("--count", o->shake.count, "shake cycles");
  plan->add_option("--base-tilt-deg", o->shake.base_tilt_deg, "shake centre tilt");
  plan->callback([o] { run_plan(*o); });
}

}  // namespace granular::motion
