// Loading primitives.yaml and pose CSVs.
#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "granular/common/data_directory.hpp"
#include "granular/common/errors.hpp"
#include "granular/motion/primitives.hpp"

namespace granular::motion {
namespace {

double number(const YAML::Node& n, const std::string& key, double lo, double hi) {
  if (!n[key]) throw UsageError(fmt::format("primitives settings: missing '{}'", key));
  double v = 0;
  try {
    v = n[key].as<double>();
  } catch (const YAML::Exception&) {
    throw UsageError(fmt::format("primitives settings: '{}' is not a number", key));
  }
  if (!(v >= lo && v <= hi) || !std::isfinite(v))
    throw UsageError(
        fmt::format("primitives settings: '{}' = {} outside [{}, {}]", key, v, lo, hi));
  return v;
}

JointsDeg six(const YAML::Node& n, const std::string& key, double lo, double hi) {
  const YAML::Node s = n[key];
  if (!s || !s.IsSequence() || s.size() != 6)
    throw UsageError(fmt::format("primitives settings: '{}' must be a list of 6 numbers", key));
  JointsDeg out{};
  for (std::size_t i = 0; i < 6; ++i) {
    out[i] = s[i].as<double>();
    if (!(out[i] >= lo && out[i] <= hi))
      throw UsageError(fmt::format("primitives settings: '{}'[{}] = {} outside [{}, {}]", key, i,
                                   out[i], lo, hi));
  }
  return out;
}

JointLimits rates(const YAML::Node& n, const std::string& key) {
  const YAML::Node s = n[key];
  if (!s) throw UsageError(fmt::format("primitives settings: missing section '{}'", key));
  JointLimits l;
  l.max_speed_deg_per_s = six(s, "max_speed_deg_per_s", 1e-3, 420);
  l.max_accel_deg_per_s2 = six(s, "max_accel_deg_per_s2", 1e-3, 1e5);
  l.max_jerk_deg_per_s3 = six(s, "max_jerk_deg_per_s3", 1e-3, 1e7);
  return l;
}

ToolLimits tool(const YAML::Node& n, const std::string& key) {
  const YAML::Node s = n[key];
  if (!s) throw UsageError(fmt::format("primitives settings: missing section '{}'", key));
  ToolLimits t;
  t.max_speed_mm_per_s = number(s, "max_speed_mm_per_s", 1e-3, 1000);
  t.max_accel_mm_per_s2 = number(s, "max_accel_mm_per_s2", 1e-3, 1e5);
  t.max_jerk_mm_per_s3 = number(s, "max_jerk_mm_per_s3", 1e-3, 1e7);
  t.max_angular_speed_deg_per_s = number(s, "max_angular_speed_deg_per_s", 1e-3, 1000);
  t.max_angular_accel_deg_per_s2 = number(s, "max_angular_accel_deg_per_s2", 1e-3, 1e5);
  t.max_angular_jerk_deg_per_s3 = number(s, "max_angular_jerk_deg_per_s3", 1e-3, 1e7);
  return t;
}

}  // namespace

PrimitiveSettings PrimitiveSettings::load(const std::filesystem::path& file) {
  YAML::Node y;
  try {
    y = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw UsageError(
        fmt::format("cannot read primitives settings {}: {}", file.string(), e.what()));
  }
  PrimitiveSettings s;
  const YAML::Node sc = y["scoop"];
  if (!sc) throw UsageError("primitives settings: missing section 'scoop'");
  s.scoop.floor_length_mm = number(sc, "floor_length_mm", 5, 200);
  s.scoop.floor_width_mm = number(sc, "floor_width_mm", 5, 200);
  s.scoop.wall_height_mm = number(sc, "wall_height_mm", 0, 100);
  s.robot_limits = rates(y, "robot_limits");
  s.move_limits = rates(y, "move_limits");
  s.tool_free_space = tool(y, "tool_free_space");
  s.tool_in_container = tool(y, "tool_in_container");
  const YAML::Node h = y["heights"];
  if (!h) throw UsageError("primitives settings: missing section 'heights'");
  s.hover_height_mm = number(h, "hover_height_mm", 0, 300);
  s.transfer_clearance_mm = number(h, "transfer_clearance_mm", 5, 300);
  s.home_height_mm = number(h, "home_height_mm", 0, 400);
  s.lip_clearance_mm = number(h, "lip_clearance_mm", 0.05, 5);
  s.wall_clearance_mm = number(h, "wall_clearance_mm", 0, 10);
  const YAML::Node ps = y["pile_stroke"];
  if (!ps) throw UsageError("primitives settings: missing section 'pile_stroke'");
  auto list = [&](const char* key, double lo, double hi) {
    const YAML::Node l = ps[key];
    if (!l || !l.IsSequence() || l.size() == 0 || l.size() > 8)
      throw UsageError(
          fmt::format("primitives settings: 'pile_stroke.{}' must be a list of 1..8 numbers", key));
    std::vector<double> out;
    for (std::size_t i = 0; i < l.size(); ++i) {
      double v = 0;
      try {
        v = l[i].as<double>();
      } catch (const YAML::Exception&) {
        throw UsageError(
            fmt::format("primitives settings: 'pile_stroke.{}'[{}] is not a number", key, i));
      }
      if (!(v >= lo && v <= hi))
        throw UsageError(fmt::format(
            "primitives settings: 'pile_stroke.{}'[{}] = {} outside [{}, {}]", key, i, v, lo, hi));
      out.push_back(v);
    }
    return out;
  };
  s.pile_pitches_deg = list("pitches_deg", 10, 70);
  s.pile_yaw_offsets_deg = list("yaw_offsets_deg", 0, 60);
  s.pile_reach_fractions = list("reach_fractions", 0.1, 1);
  s.pile_turns_deg = list("turns_deg", 0, 90);
  s.pile_max_radius_mm = number(ps, "max_radius_mm", 1, 100);
  s.pile_start_max_radius_mm = number(ps, "start_max_radius_mm", 1, 100);
  s.pile_min_length_mm = number(ps, "min_length_mm", 1, 50);
  const YAML::Node p = y["pour"];
  if (!p) throw UsageError("primitives settings: missing section 'pour'");
  s.pour_max_tilt_speed_deg_per_s = number(p, "max_tilt_speed_deg_per_s", 1, 400);
  s.pour_max_tilt_accel_deg_per_s2 = number(p, "max_tilt_accel_deg_per_s2", 1, 1e5);
  s.pour_max_tilt_jerk_deg_per_s3 = number(p, "max_tilt_jerk_deg_per_s3", 1, 1e7);
  s.pour_hold_s = number(p, "hold_s", 0, 60);
  s.pour_return_accel_factor = number(p, "return_accel_factor", 0.01, 1);
  s.pour_min_angle_deg = number(p, "min_angle_deg", 0, 180);
  s.pour_max_angle_deg = number(p, "max_angle_deg", s.pour_min_angle_deg, 180);
  s.pour_yaw_deg = number(p, "yaw_deg", -180, 180);
  const YAML::Node k = y["shake"];
  if (!k) throw UsageError("primitives settings: missing section 'shake'");
  s.shake_max_amplitude_deg = number(k, "max_amplitude_deg", 0.01, 45);
  s.shake_max_frequency_hz = number(k, "max_frequency_hz", 0.01, 50);
  s.shake_max_count = static_cast<int>(number(k, "max_count", 1, 1000));
  const YAML::Node e = y["empty"];
  if (!e) throw UsageError("primitives settings: missing section 'empty'");
  s.empty_tilt_deg = number(e, "tilt_deg", 30, 170);
  s.empty_yaw_deg = number(e, "yaw_deg", -180, 180);
  s.empty_hold_s = number(e, "hold_s", 0, 60);
  s.empty_height_above_rim_mm = number(e, "height_above_rim_mm", 0, 300);
  s.level_hold_s = number(y["level"] ? y["level"] : YAML::Node(), "hold_s", 0, 60);
  const YAML::Node d = y["demonstrations"];
  if (!d || !d["scoop"] || !d["scrape"])
    throw UsageError("primitives settings: 'demonstrations' needs scoop and scrape");
  const auto dir = file.parent_path();
  s.scoop_demo = dir / d["scoop"].as<std::string>();
  s.scrape_demo = dir / d["scrape"].as<std::string>();
  if (d["scoop_duration_s"]) s.scoop_duration_s = number(d, "scoop_duration_s", 0.5, 60);
  if (d["scrape_duration_s"]) s.scrape_duration_s = number(d, "scrape_duration_s", 0.5, 60);
  return s;
}

std::filesystem::path default_motion_data_dir() {
  if (const char* env = std::getenv("GRANULAR_MOTION_DATA"); env && *env) return env;
  return data_directory() / "motion";
}

std::vector<PoseSample> load_pose_csv(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in) throw UsageError(fmt::format("cannot open demonstration {}", csv.string()));
  std::vector<PoseSample> out;
  std::string line;
  int number_of_line = 0;
  while (std::getline(in, line)) {
    ++number_of_line;
    if (line.empty() || line[0] == '#' || line.rfind("t_s", 0) == 0) continue;
    std::stringstream ss(line);
    std::array<double, 8> v{};
    for (std::size_t i = 0; i < 8; ++i) {
      std::string cell;
      if (!std::getline(ss, cell, ','))
        throw UsageError(fmt::format("{}:{}: expected 8 columns", csv.string(), number_of_line));
      try {
        v[i] = std::stod(cell);
      } catch (const std::exception&) {
        throw UsageError(
            fmt::format("{}:{}: '{}' is not a number", csv.string(), number_of_line, cell));
      }
    }
    Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw UsageError(
          fmt::format("{}:{}: quaternion is not normalised", csv.string(), number_of_line));
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    if (!out.empty() && !(v[0] > out.back().t_s))
      throw UsageError(fmt::format("{}:{}: times must increase", csv.string(), number_of_line));
    out.push_back({v[0], pose});
  }
  if (out.size() < 10) throw UsageError(fmt::format("{}: fewer than 10 samples", csv.string()));
  return out;
}

void write_pose_csv(const std::filesystem::path& csv, const std::vector<PoseSample>& samples) {
  std::ofstream out(csv);
  if (!out) throw UsageError(fmt::format("cannot write {}", csv.string()));
  out << "t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  for (const auto& s : samples) {
    const Eigen::Quaterniond q(s.pose.linear());
    const Eigen::Vector3d p = s.pose.translation();
    out << fmt::format("{:.4f},{:.5f},{:.5f},{:.5f},{:.9f},{:.9f},{:.9f},{:.9f}\n", s.t_s, p.x(),
                       p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
  }
}

}  // namespace granular::motion
