#include "granular/supervisor/scoop_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "granular/common/angles.hpp"

namespace granular::supervisor {

namespace {
// Under this a point counts as the container's centre (no direction to go radially), mm.
constexpr double kAtCentreMm = 1e-6;
// The least radius a direction is taken from (avoids dividing by zero at the centre), mm.
constexpr double kMinRadiusMm = 1e-9;
}  // namespace

double golden_turn_deg(int k) {
  return golden_angle_deg * k;
}

bool at_centre(const PointMm& point) {
  return std::hypot(point.x_mm, point.y_mm) <= kAtCentreMm;
}

double distance_mm(const PointMm& a, const PointMm& b) {
  return std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
}

ScoopPath rotated_about_centre(const ScoopPath& path, double angle_deg) {
  const double a = deg_to_rad_stepwise(angle_deg), c = std::cos(a), sn = std::sin(a);
  auto r = [&](const PointMm& q) {
    return PointMm{c * q.x_mm - sn * q.y_mm, sn * q.x_mm + c * q.y_mm};
  };
  return {r(path.start), r(path.end)};
}

ScoopPath golden_turn(const ScoopPath& path, int k) {
  return rotated_about_centre(path, golden_turn_deg(k));
}

ScoopPath radial_path(const ScoopPath& path, double min_length_mm) {
  if (at_centre(path.end)) return path;
  const double end_r = std::hypot(path.end.x_mm, path.end.y_mm);
  const double len = std::max(min_length_mm, distance_mm(path.end, path.start));
  const double k = std::max(0.0, end_r - len) / end_r;
  return {{k * path.end.x_mm, k * path.end.y_mm}, path.end};
}

bool ends_within(const PointMm& a_start, const PointMm& a_end, const PointMm& b_start,
                 const PointMm& b_end, double start_within_mm, double end_within_mm) {
  return distance_mm(a_start, b_start) < start_within_mm &&
         distance_mm(a_end, b_end) < end_within_mm;
}

bool same_band(const Stroke& a, const Stroke& b, double within_mm) {
  return ends_within(a.from, a.to, b.from, b.to, within_mm, within_mm);
}

bool same_band(const ScoopPath& a, const ScoopPath& b, double start_within_mm,
               double end_within_mm) {
  return ends_within(a.start, a.end, b.start, b.end, start_within_mm, end_within_mm);
}

Stroke stroke_toward(const PointMm& from, const PointMm& pile_point, double short_mm) {
  const double dx = pile_point.x_mm - from.x_mm, dy = pile_point.y_mm - from.y_mm,
               len = std::hypot(dx, dy);
  const double k = len > short_mm ? (len - short_mm) / len : 0.0;
  return {from, {from.x_mm + k * dx, from.y_mm + k * dy}};
}

ScoopPath scoop_path_to(const ScoopPath& path, const PointMm& pile_point, double min_length_mm) {
  const PointMm& w = pile_point;
  ScoopPath p{path.start, w};
  if (distance_mm(w, p.start) < min_length_mm) {
    const double r = std::max(kMinRadiusMm, std::hypot(w.x_mm, w.y_mm));
    p.start = {w.x_mm - w.x_mm / r * min_length_mm, w.y_mm - w.y_mm / r * min_length_mm};
  }
  return p;
}

ScoopPath pile_approach(const ScoopPath& path,
                        const std::function<std::optional<double>(const ScoopPath&)>& swept_mg_of,
                        double max_back_mm, double step_mm, double slack_fraction) {
  const double dx = path.end.x_mm - path.start.x_mm, dy = path.end.y_mm - path.start.y_mm;
  const double length_mm = std::hypot(dx, dy);
  if (!(length_mm > 0.0) || !(step_mm > 0.0)) return path;
  const double ux = dx / length_mm, uy = dy / length_mm;
  const double radius_mm = std::hypot(path.end.x_mm, path.end.y_mm);
  std::vector<std::pair<ScoopPath, double>> candidates;
  for (int k = 0; k * step_mm <= max_back_mm + 1e-9; ++k) {
    const double back = k * step_mm;
    const ScoopPath p{{path.start.x_mm - back * ux, path.start.y_mm - back * uy}, path.end};
    if (k > 0 && std::hypot(p.start.x_mm, p.start.y_mm) > radius_mm) break;  // off the floor
    const std::optional<double> swept = swept_mg_of(p);
    if (!swept) break;
    candidates.emplace_back(p, *swept);
  }
  double most_mg = 0.0;
  for (const auto& c : candidates) most_mg = std::max(most_mg, c.second);
  for (const auto& c : candidates)
    if (c.second >= (1.0 - slack_fraction) * most_mg) return c.first;
  return path;
}

}  // namespace granular::supervisor
