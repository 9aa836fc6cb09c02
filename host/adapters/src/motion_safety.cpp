#include "granular/adapters/motion_safety.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace granular::adapters {

motion::JointTrajectory scale_speed(const motion::JointTrajectory& t, double speed_scale) {
  if (!(speed_scale >= 0.1 && speed_scale <= 1.0))
    throw std::invalid_argument(fmt::format("speed scale {} is outside 0.1..1", speed_scale));
  if (speed_scale == 1.0 || t.size() < 2) return t;
  const auto& in = t.samples();
  const double last = static_cast<double>(in.size() - 1);
  const auto n = static_cast<std::size_t>(std::ceil(last / speed_scale - 1e-9)) + 1;
  std::vector<motion::JointsDeg> out;
  out.reserve(n);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double u = static_cast<double>(i) * speed_scale;  // position in input samples
    const auto k = static_cast<std::size_t>(std::floor(u));
    const double f = u - static_cast<double>(k);
    motion::JointsDeg q = in[k];
    if (k + 1 < in.size())
      for (std::size_t j = 0; j < q.size(); ++j) q[j] += f * (in[k + 1][j] - in[k][j]);
    out.push_back(q);
  }
  out.push_back(in.back());
  return motion::JointTrajectory(t.period(), std::move(out));
}

std::vector<Eigen::Vector3d> tool_points_in_base(const motion::Irb120& robot,
                                                 const motion::JointsDeg& q,
                                                 const supervisor::ScooperConfig& scooper) {
  const Eigen::Isometry3d flange = robot.forward(q);
  const Eigen::Isometry3d scoop = flange * robot.tcp();
  std::vector<Eigen::Vector3d> points;
  points.reserve(9);
  const Eigen::Vector3d a = flange.translation(), b = scoop.translation();
  for (const double f : {0.0, 0.25, 0.5, 0.75, 1.0}) points.push_back(a + f * (b - a));
  const double hx = scooper.floor_length_mm / 2, hy = scooper.floor_width_mm / 2;
  const double z = scooper.wall_height_mm;
  for (const double sx : {-1.0, 1.0})
    for (const double sy : {-1.0, 1.0})
      points.push_back(scoop * Eigen::Vector3d(sx * hx, sy * hy, z));
  return points;
}

namespace {
const char* point_name(std::size_t i) {
  if (i == 0) return "the flange";
  if (i < 4) return "the tool";
  if (i == 4) return "the scoop's centre";
  return "a corner of the scoop";
}

bool inside(const supervisor::KeepOutBox& b, const Eigen::Vector3d& p) {
  for (std::size_t k = 0; k < 3; ++k) {
    const double v = p[static_cast<Eigen::Index>(k)];
    if (!(v >= b.min_mm[k] && v <= b.max_mm[k])) return false;
  }
  return true;
}
}  // namespace

std::optional<std::string> keep_out_violation(const motion::Irb120& robot,
                                              const motion::JointTrajectory& t,
                                              const supervisor::ScooperConfig& scooper,
                                              const std::vector<supervisor::KeepOutBox>& boxes) {
  if (boxes.empty()) return std::nullopt;
  const double period_s = std::chrono::duration<double>(t.period()).count();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto points = tool_points_in_base(robot, t.samples()[i], scooper);
    for (std::size_t p = 0; p < points.size(); ++p)
      for (const auto& box : boxes)
        if (inside(box, points[p]))
          return fmt::format(
              "keep-out box {}: {} would reach ({:.1f}, {:.1f}, {:.1f}) mm at {:.2f} s of the "
              "motion (cell file key keep_out)",
              box.name, point_name(p), points[p].x(), points[p].y(), points[p].z(),
              static_cast<double>(i) * period_s);
  }
  return std::nullopt;
}

}  // namespace granular::adapters
