#include "granular/world/calibrate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "granular/common/angles.hpp"
#include "granular/world/scripted_tool.hpp"

namespace granular::world {

double CalibrationRow::mean_mg() const {
  return trials_mg.empty() ? 0.0
                           : std::accumulate(trials_mg.begin(), trials_mg.end(), 0.0) /
                                 static_cast<double>(trials_mg.size());
}
double CalibrationRow::sd_mg() const {
  if (trials_mg.size() < 2) return 0.0;
  const double m = mean_mg();
  double s = 0.0;
  for (double v : trials_mg) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(trials_mg.size() - 1));
}
double CalibrationRow::min_mg() const {
  return trials_mg.empty() ? 0.0 : *std::min_element(trials_mg.begin(), trials_mg.end());
}
double CalibrationRow::max_mg() const {
  return trials_mg.empty() ? 0.0 : *std::max_element(trials_mg.begin(), trials_mg.end());
}

namespace {

Eigen::Isometry3d parked(const WorldConfig& cell) {
  return scoop_pose_with_lip_at(cell.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 60.0),
                                0.0, 0.0, cell.scoop);
}

WorldConfig with_mass(WorldConfig cell, double mass_mg) {
  cell.initial_layout = InitialLayout::even_layer;
  cell.initial_mass_mg = mass_mg;
  return cell;
}

// The straight stroke of the paper's scooping primitive: 30 mm toward the wall (+x).
const Eigen::Vector2d kStrokeStart(0.5, 0.0), kStrokeEnd(30.5, 0.0);

}  // namespace

double trial_straight_scoop(const WorldConfig& cell, double container_mg, std::uint64_t seed) {
  World w(with_mass(cell, container_mg), seed);
  ScriptedTool tool(w, parked(cell));
  scoop_stroke(tool, cell, kStrokeStart, kStrokeEnd);
  tool.hold(0.5);
  return w.mass_in_scoop_mg();
}

double trial_scoop_after_piles(const WorldConfig& cell, double container_mg, int pile_strokes,
                               std::uint64_t seed) {
  World w(with_mass(cell, container_mg), seed);
  ScriptedTool tool(w, parked(cell));
  // Plough strokes from all around the floor toward the wall point ahead of the scoop's
  // stroke, fanning out: they gather a pile where the scoop will end.
  const Eigen::Vector2d wall_point(22.0, 0.0);
  for (int i = 0; i < pile_strokes; ++i) {
    const double a =
        deg_to_rad_stepwise(pile_strokes == 1 ? 0.0 : -60.0 + 120.0 * i / (pile_strokes - 1));
    const Eigen::Vector2d from = wall_point - 46.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
    pile_stroke(tool, cell, from, wall_point);
  }
  scoop_stroke(tool, cell, kStrokeStart, kStrokeEnd);
  tool.hold(0.5);
  return w.mass_in_scoop_mg();
}

std::pair<double, double> trial_pour(const WorldConfig& cell, double tilt_deg, double accel,
                                     std::uint64_t seed) {
  World w(with_mass(cell, 8000.0), seed);
  ScriptedTool tool(w, parked(cell));
  scoop_stroke(tool, cell, kStrokeStart, kStrokeEnd);
  tool.hold(0.3);
  const double in_scoop = w.mass_in_scoop_mg();
  pour_into_target(tool, cell, tilt_deg, accel);
  return {in_scoop, w.mass_in_target_mg()};
}

std::vector<CalibrationRow> run_calibration(const CalibrationOptions& o) {
  if (o.trials < 1) throw std::invalid_argument("run_calibration: trials must be >= 1");
  std::vector<CalibrationRow> rows;
  auto seeds = [&](auto&& f) {
    std::vector<double> v;
    for (int i = 0; i < o.trials; ++i) v.push_back(f(o.seed + static_cast<std::uint64_t>(i)));
    return v;
  };
  rows.push_back({"straight scoop from 1000 mg (even layer)", "8-11 mg (Table 1)", 8.0, 11.0,
                  seeds([&](std::uint64_t s) { return trial_straight_scoop(o.cell, 1000.0, s); })});
  rows.push_back({"straight scoop from 3000 mg (even layer)", "120-140 mg (Table 1)", 120.0, 140.0,
                  seeds([&](std::uint64_t s) { return trial_straight_scoop(o.cell, 3000.0, s); })});
  rows.push_back({"straight scoop from 2000 mg (no pile, reference)", "(between the two above)",
                  8.0, 140.0,
                  seeds([&](std::uint64_t s) { return trial_straight_scoop(o.cell, 2000.0, s); })});
  rows.push_back(
      {"scoop from 2000 mg after 2 pile strokes", "about 120 mg possible (Fig. 7)", 90.0, 150.0,
       seeds([&](std::uint64_t s) { return trial_scoop_after_piles(o.cell, 2000.0, 2, s); })});
  for (double tilt : {30.0, 37.5, 45.0}) {
    CalibrationRow in{fmt::format("in scoop before the pour (from 8000 mg)"),
                      "420-660 mg (Table 2)",
                      420.0,
                      660.0,
                      {}};
    CalibrationRow out{fmt::format("bulk pour at {:.1f} deg tilt, 240 deg/s^2, 1 s", tilt),
                       "45-120 mg (Table 2)",
                       45.0,
                       120.0,
                       {}};
    for (int i = 0; i < o.trials; ++i) {
      const auto [m_in, m_out] =
          trial_pour(o.cell, tilt, 240.0, o.seed + static_cast<std::uint64_t>(i));
      in.trials_mg.push_back(m_in);
      out.trials_mg.push_back(m_out);
    }
    if (tilt == 30.0) rows.push_back(in);
    rows.push_back(out);
  }
  CalibrationRow below{"pour at 15 deg (below onset)", "nothing (< 30 deg)", 0.0, 0.0, {}};
  CalibrationRow above{"share poured at 85 deg (far above), %", "all (> 80 deg)", 100.0, 100.0, {}};
  for (int i = 0; i < o.trials; ++i) {
    below.trials_mg.push_back(
        trial_pour(o.cell, 15.0, 240.0, o.seed + static_cast<std::uint64_t>(i)).second);
    const auto [m_in, m_out] =
        trial_pour(o.cell, 85.0, 240.0, o.seed + static_cast<std::uint64_t>(i));
    above.trials_mg.push_back(m_in > 0 ? 100.0 * m_out / m_in : 0.0);
  }
  rows.push_back(below);
  rows.push_back(above);
  return rows;
}

std::string format_calibration(const std::vector<CalibrationRow>& rows) {
  std::string out = fmt::format("{:<50} {:<32} {}\n", "observation", "paper",
                                "simulated: mean +- sd [min, max] (n)");
  for (const auto& r : rows)
    out += fmt::format("{:<50} {:<32} {:.1f} +- {:.1f} [{:.1f}, {:.1f}] ({})\n", r.observation,
                       r.paper, r.mean_mg(), r.sd_mg(), r.min_mg(), r.max_mg(), r.trials_mg.size());
  return out;
}

}  // namespace granular::world
