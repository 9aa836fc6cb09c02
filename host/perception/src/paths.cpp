// Scooping path and greedy pile-building strokes toward the wall point.
#include "granular/perception/paths.hpp"

#include <algorithm>
#include <cmath>

#include "granular/common/errors.hpp"

namespace granular::perception {
namespace {

struct MassCell {
  cv::Point2d at_mm;
  double mass_mg;
};

// The mass map on about 1 mm cells (centre of mass of each cell, summed mass).
std::vector<MassCell> coarse_cells(const MassMap& mass_map, const Calibration& calibration) {
  const int factor = std::max(1, static_cast<int>(std::lround(1.0 / calibration.mm_per_px)));
  const int cols = mass_map.mass_mg.cols / factor + 1;
  const int rows = mass_map.mass_mg.rows / factor + 1;
  std::vector<double> m(static_cast<size_t>(cols * rows), 0.0), su(m), sv(m);
  for (int r = 0; r < mass_map.mass_mg.rows; ++r) {
    const float* p = mass_map.mass_mg.ptr<float>(r);
    for (int c = 0; c < mass_map.mass_mg.cols; ++c) {
      if (p[c] <= 0.0F) continue;
      const auto i = static_cast<size_t>(r / factor) * static_cast<size_t>(cols) +
                     static_cast<size_t>(c / factor);
      const double w = p[c];
      m[i] += w;
      su[i] += w * c;
      sv[i] += w * r;
    }
  }
  std::vector<MassCell> cells;
  for (size_t i = 0; i < m.size(); ++i) {
    if (m[i] > 0.0) cells.push_back({calibration.to_mm({su[i] / m[i], sv[i] / m[i]}), m[i]});
  }
  return cells;
}

double distance_to_segment(cv::Point2d p, const Segment& s) {
  const cv::Point2d d = s.to_mm - s.from_mm;
  const double len2 = d.dot(d);
  const double t = len2 > 0.0 ? std::clamp((p - s.from_mm).dot(d) / len2, 0.0, 1.0) : 0.0;
  return cv::norm(p - (s.from_mm + t * d));
}

cv::Point2d clamp_to_disk(cv::Point2d p, double radius) {
  const double r = cv::norm(p);
  return r > radius ? p * (radius / r) : p;
}

// Points evenly spaced along all contours (closed polygons), at most `count`.
std::vector<cv::Point2d> contour_candidates(const Clustering& clustering, int count) {
  double perimeter = 0.0;
  for (const auto& cluster : clustering.clusters) {
    const auto& c = cluster.contour_mm;
    for (size_t i = 0; i < c.size(); ++i) perimeter += cv::norm(c[(i + 1) % c.size()] - c[i]);
  }
  std::vector<cv::Point2d> out;
  if (perimeter <= 0.0 || count <= 0) return out;
  const double spacing = perimeter / count;
  double next = spacing / 2.0, walked = 0.0;
  for (const auto& cluster : clustering.clusters) {
    const auto& c = cluster.contour_mm;
    for (size_t i = 0; i < c.size(); ++i) {
      const cv::Point2d a = c[i], b = c[(i + 1) % c.size()];
      const double len = cv::norm(b - a);
      while (len > 0.0 && next <= walked + len) {
        out.push_back(a + (b - a) * ((next - walked) / len));
        next += spacing;
      }
      walked += len;
    }
  }
  return out;
}

}  // namespace

double Segment::length_mm() const {
  return cv::norm(to_mm - from_mm);
}

Paths plan_paths(const MassMap& mass_map, const Clustering& clustering,
                 const Calibration& calibration, const PathOptions& options) {
  if (!(options.scoop_width_mm > 0.0) || options.wall_margin_mm < 0.0 ||
      options.stroke_wall_margin_mm < 0.0 || !(options.min_scoop_length_mm > 0.0) ||
      options.min_stroke_length_mm < 0.0 || options.max_strokes < 0 ||
      options.min_gain_fraction < 0.0 || options.max_candidates < 1) {
    throw UsageError("path planning: options out of range");
  }
  Paths out;
  out.usable_radius_mm =
      calibration.radius_mm() - options.wall_margin_mm - options.scoop_width_mm / 2.0;
  if (out.usable_radius_mm <= options.min_scoop_length_mm / 2.0) {
    throw UsageError("path planning: the wall margin and scoop width leave no usable floor");
  }
  const double usable = out.usable_radius_mm;
  const cv::Point2d centroid = clustering.main_centroid_mm();
  const double centroid_r = cv::norm(centroid);
  const cv::Point2d direction =
      centroid_r > 1.0 ? centroid * (1.0 / centroid_r) : cv::Point2d{1.0, 0.0};
  out.wall_point_mm = direction * usable;

  cv::Point2d start = clamp_to_disk(centroid, usable);
  if (cv::norm(out.wall_point_mm - start) < options.min_scoop_length_mm) {
    start = out.wall_point_mm - direction * options.min_scoop_length_mm;
  }
  out.scoop = {start, out.wall_point_mm};

  if (mass_map.total_mass_mg <= 0.0 || options.max_strokes == 0) return out;
  std::vector<MassCell> cells = coarse_cells(mass_map, calibration);
  std::vector<Segment> candidates;
  const double stroke_start_radius =
      std::max(usable, calibration.radius_mm() - options.stroke_wall_margin_mm);
  out.stroke_start_radius_mm = stroke_start_radius;
  for (const auto& p : contour_candidates(clustering, options.max_candidates)) {
    const Segment s{clamp_to_disk(p, stroke_start_radius), out.wall_point_mm};
    if (s.length_mm() >= options.min_stroke_length_mm) candidates.push_back(s);
  }
  // Each candidate's band (cells within half the scoop width of its segment), once.
  const double half_width = options.scoop_width_mm / 2.0;
  std::vector<std::vector<size_t>> bands(candidates.size());
  for (size_t j = 0; j < candidates.size(); ++j) {
    for (size_t i = 0; i < cells.size(); ++i) {
      if (distance_to_segment(cells[i].at_mm, candidates[j]) <= half_width) bands[j].push_back(i);
    }
  }
  std::vector<bool> gathered(cells.size(), false);
  std::vector<bool> used(candidates.size(), false);
  while (static_cast<int>(out.strokes.size()) < options.max_strokes) {
    double best_gain = 0.0;
    size_t best = 0;
    for (size_t j = 0; j < candidates.size(); ++j) {
      if (used[j]) continue;
      double gain = 0.0;
      for (const size_t i : bands[j]) {
        if (!gathered[i]) gain += cells[i].mass_mg;
      }
      if (gain > best_gain) {
        best_gain = gain;
        best = j;
      }
    }
    if (best_gain <= 0.0 || best_gain < options.min_gain_fraction * mass_map.total_mass_mg) break;
    for (const size_t i : bands[best]) gathered[i] = true;
    used[best] = true;
    out.strokes.push_back({candidates[best], best_gain});
    out.strokes_gathered_mg += best_gain;
  }
  return out;
}

std::vector<Stroke> plan_gathering(const MassMap& mass_map, const Calibration& calibration,
                                   cv::Point2d pile_point_mm, const PathOptions& options) {
  if (!(options.scoop_width_mm > 0.0) || options.stroke_wall_margin_mm < 0.0 ||
      options.min_stroke_length_mm < 0.0 || options.max_strokes < 0 ||
      options.min_gain_fraction < 0.0 || !(options.gather_overlap >= 0.0) ||
      !(options.gather_overlap < 1.0)) {
    throw UsageError("gathering strokes: options out of range");
  }
  std::vector<Stroke> out;
  if (mass_map.total_mass_mg <= 0.0 || options.max_strokes == 0) return out;
  const double usable =
      calibration.radius_mm() - options.wall_margin_mm - options.scoop_width_mm / 2.0;
  const double start_radius =
      std::max(usable, calibration.radius_mm() - options.stroke_wall_margin_mm);
  const double pile_r = cv::norm(pile_point_mm);
  const double pile_angle = pile_r > 1e-9 ? std::atan2(pile_point_mm.y, pile_point_mm.x) : 0.0;
  // The starts: from the point opposite P along the start circle, a step of (1 - overlap)
  // scoop widths of arc each, alternately either side, until they come within the shortest
  // stroke of P.
  const double step_rad =
      (1.0 - options.gather_overlap) * options.scoop_width_mm / std::max(start_radius, 1e-9);
  const double far = pile_angle + CV_PI;
  std::vector<cv::Point2d> starts;
  auto at = [&](double angle) {
    return cv::Point2d(std::cos(angle), std::sin(angle)) * start_radius;
  };
  const int steps = static_cast<int>(std::floor(CV_PI / step_rad));
  for (int k = 0; k <= steps; ++k) {
    for (const int side : {+1, -1}) {
      if (k == 0 && side < 0) continue;
      const cv::Point2d p = at(far + side * k * step_rad);
      if (cv::norm(p - pile_point_mm) >= options.min_stroke_length_mm) starts.push_back(p);
    }
  }
  const std::vector<MassCell> cells = coarse_cells(mass_map, calibration);
  std::vector<bool> gathered(cells.size(), false);
  const double half_width = options.scoop_width_mm / 2.0;
  for (const cv::Point2d& from : starts) {
    if (static_cast<int>(out.size()) >= options.max_strokes) break;
    const Segment s{from, pile_point_mm};
    double gain = 0.0;
    std::vector<size_t> band;
    for (size_t i = 0; i < cells.size(); ++i) {
      if (gathered[i] || distance_to_segment(cells[i].at_mm, s) > half_width) continue;
      band.push_back(i);
      gain += cells[i].mass_mg;
    }
    if (gain <= 0.0 || gain < options.min_gain_fraction * mass_map.total_mass_mg) continue;
    for (const size_t i : band) gathered[i] = true;
    out.push_back({s, gain});
  }
  return out;
}

}  // namespace granular::perception
