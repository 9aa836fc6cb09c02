#include "granular/adapters/cell_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

#include "granular/adapters/egm_robot.hpp"
#include "granular/adapters/motion_safety.hpp"
#include "granular/motion/primitives.hpp"

namespace granular::adapters {
namespace {

using Plan = std::function<motion::JointTrajectory()>;
constexpr const char* kSourceKey = "source.floor_centre_in_base_mm";
constexpr const char* kTargetKey = "target.floor_centre_in_base_mm";

/// Smallest distance from the tool's points along `t` to the keep-out boxes (mm), and the
/// box it is to; infinity without boxes.
std::pair<double, std::string> keep_out_clearance(const motion::Irb120& robot,
                                                  const motion::JointTrajectory& t,
                                                  const supervisor::CellConfig& cell) {
  double best = std::numeric_limits<double>::infinity();
  std::string name;
  if (cell.keep_out.empty()) return {best, name};
  const std::size_t step = std::max<std::size_t>(1, t.size() / 200);
  for (std::size_t i = 0; i < t.size(); i += step) {
    for (const auto& p : tool_points_in_base(robot, t.samples()[i], cell.scooper)) {
      for (const auto& b : cell.keep_out) {
        double d2 = 0;
        for (std::size_t k = 0; k < 3; ++k) {
          const double v = p[static_cast<Eigen::Index>(k)];
          const double out = std::max({b.min_mm[k] - v, 0.0, v - b.max_mm[k]});
          d2 += out * out;
        }
        if (std::sqrt(d2) < best) {
          best = std::sqrt(d2);
          name = b.name;
        }
      }
    }
  }
  return {best, name};
}

std::string keep_out_key(const supervisor::CellConfig& cell, const std::string& name) {
  for (std::size_t i = 0; i < cell.keep_out.size(); ++i)
    if (cell.keep_out[i].name == name) return fmt::format("keep_out[{}] ({})", i, name);
  return "keep_out";
}

class Checker {
 public:
  Checker(const supervisor::CellConfig& cell, const CellCheckSettings& s,
          const motion::Primitives& p)
      : cell_(cell), s_(s), p_(p) {}

  /// Plans one motion from `from`, checks it, records a line. Returns its end (or nullopt).
  std::optional<motion::JointsDeg> check(const std::string& motion, const char* key,
                                         const motion::JointsDeg& from,
                                         const std::function<motion::JointTrajectory()>& plan,
                                         bool problem_if_unplanned = true) {
    motion::JointTrajectory t;
    try {
      t = plan();
    } catch (const std::exception& e) {
      lines_.push_back({!problem_if_unplanned, motion,
                        std::string("cannot be planned: ") + e.what(),
                        problem_if_unplanned ? key : ""});
      return std::nullopt;
    }
    (void)from;
    if (t.empty()) {
      lines_.push_back({true, motion, "no motion needed", ""});
      return std::nullopt;
    }
    const auto& limits = p_.robot().limits();
    const motion::JointTrajectory scaled = scale_speed(t, cell_.robot.speed_scale);
    double min_q5 = std::numeric_limits<double>::infinity(), worst_speed_fraction = 0;
    const double dt = std::chrono::duration<double>(scaled.period()).count();
    bool outside = false;
    for (std::size_t i = 0; i < scaled.size(); ++i) {
      const auto& q = scaled.samples()[i];
      min_q5 = std::min(min_q5, std::abs(q[4]));
      outside = outside || !limits.within(q, 1e-6);
      if (i > 0)
        for (std::size_t j = 0; j < 6; ++j)
          worst_speed_fraction =
              std::max(worst_speed_fraction, std::abs(q[j] - scaled.samples()[i - 1][j]) / dt /
                                                 limits.max_speed_deg_per_s[j]);
    }
    const auto [clearance, box] = keep_out_clearance(p_.robot(), t, cell_);
    std::string detail = fmt::format(
        "{:.1f} s at speed scale {}, min |joint 5| {:.1f} deg, "
        "peak joint speed {:.0f} % of its limit",
        scaled.duration_s(), cell_.robot.speed_scale, min_q5, 100 * worst_speed_fraction);
    if (std::isfinite(clearance))
      detail += fmt::format(", {:.0f} mm from keep-out box {}", clearance, box);
    if (const auto v = keep_out_violation(p_.robot(), t, cell_.scooper, cell_.keep_out)) {
      lines_.push_back(
          {false, motion, *v + "; " + detail, keep_out_key(cell_, box) + " or " + key});
    } else if (outside) {
      lines_.push_back({false, motion, "leaves the joint position limits; " + detail, key});
    } else if (worst_speed_fraction > 1.0 + 1e-9) {
      lines_.push_back({false, motion, "exceeds a joint speed limit; " + detail, key});
    } else if (min_q5 < s_.wrist_margin_deg) {
      lines_.push_back({false, motion,
                        fmt::format("passes within {:.1f} deg of the wrist singularity (margin "
                                    "{} deg); {}",
                                    min_q5, s_.wrist_margin_deg, detail),
                        key});
    } else {
      lines_.push_back({true, motion, detail, ""});
    }
    return t.back();
  }

  /// A family of candidates the method chooses among: each is noted; only all failing is a
  /// problem (one line summarising).
  void family(const std::string& name, const char* key,
              const std::vector<std::pair<std::string, Plan>>& candidates,
              const motion::JointsDeg& from) {
    const std::size_t first = lines_.size();
    int good = 0;
    for (const auto& [label, plan] : candidates)
      if (check(name + " " + label, key, from, plan, false) && lines_.back().ok) ++good;
    for (std::size_t i = first; i < lines_.size(); ++i) lines_[i].ok = true;  // notes
    if (good == 0)
      lines_.push_back(
          {false, name, fmt::format("none of the {} directions plans", candidates.size()), key});
  }

  std::vector<CellCheckLine> lines_;

 private:
  const supervisor::CellConfig& cell_;
  const CellCheckSettings& s_;
  const motion::Primitives& p_;
};

}  // namespace

std::vector<CellCheckLine> check_cell(const supervisor::CellConfig& cell,
                                      const CellCheckSettings& settings) {
  std::optional<motion::Primitives> primitives;
  try {
    primitives.emplace(primitives_for(cell));
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    return {{false, "home above the source", std::string("cannot be planned: ") + e.what(),
             kSourceKey}};
  }
  const motion::Primitives& p = *primitives;
  Checker c(cell, settings, p);
  const motion::JointsDeg home = p.home_joints();
  // The arm arrives at home from wherever it is: from the joints' zero here.
  c.check("home", kSourceKey, home, [&] { return p.home(motion::JointsDeg{0, 0, 0, 0, 60, 0}); });

  std::vector<std::pair<std::string, Plan>> scoops, strokes;
  const double radius = cell.source.inner_diameter_mm / 2;
  for (int i = 0; i < settings.directions; ++i) {
    const double deg = 360.0 * i / settings.directions;
    const double rad = deg * std::numbers::pi / 180.0;
    const Eigen::Vector2d dir{std::cos(rad), std::sin(rad)};
    const std::string label = fmt::format("toward {:.0f} deg", deg);
    // From the centre to where the pile forms (16 mm out), pulled toward the centre as the
    // robot adapter does when the scoop body would touch the wall.
    scoops.emplace_back(label, [&p, home, dir] {
      Eigen::Vector2d a = 0.0 * dir, b = 16.0 * dir;
      for (int attempt = 0;; ++attempt) {
        auto plan = p.try_scoop(home, a, b, 25.0);
        if (plan || attempt >= 8) return std::move(plan).value_or_throw();
        a = 0.9 * a - 0.1 * b;  // the start backs off toward the far side a little
        b *= 0.9;
      }
    });
    strokes.emplace_back(label, [&p, home, dir, radius] {
      return p.try_pile_stroke(home, -0.8 * radius * dir, 16.0 * dir).value_or_throw().trajectory;
    });
  }
  c.family("scoop", kSourceKey, scoops, home);
  c.family("pile stroke", kSourceKey, strokes, home);
  const auto& s = p.settings();
  for (const double angle : {s.pour_min_angle_deg, s.pour_max_angle_deg})
    c.check(fmt::format("bulk pour at {:.0f} deg", angle), kSourceKey, home,
            [&] { return p.bulk_pour(home, angle, 1.0); });
  motion::ShakeParams shake;
  shake.base_tilt_deg = 40.0;
  shake.amplitude_deg = 1.0;
  shake.frequency_hz = 3.0;
  shake.count = 3;
  c.check("shake at 40 deg", kSourceKey, home, [&] { return p.shake(home, shake); });
  if (const auto over_target = c.check("transfer to the target", kTargetKey, home,
                                       [&] { return p.transfer_and_empty(home); }))
    c.check("back home from the target", kTargetKey, *over_target,
            [&] { return p.home(*over_target); });
  c.check("crash recovery: empty into the source", kSourceKey, home,
          [&] { return p.bulk_pour(home, 80.0, 1.0); });
  return c.lines_;
}

}  // namespace granular::adapters
