// The silica preset driven by host/motion's real primitives (planned joint trajectories,
// forward kinematics to the scoop pose, one world step per EGM sample), beside the paper.
// No servo lag here (the simulated controller adds that in the cell).
//   world_calibrate_primitives [trials]
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "granular/motion/primitives.hpp"
#include "granular/world/calibrate.hpp"
#include "granular/world/world.hpp"

namespace gm = granular::motion;
namespace gw = granular::world;
using namespace std::chrono_literals;

namespace {

struct Runner {
  gw::World& world;
  const gm::Primitives& prim;
  gm::JointsDeg q;
  granular::Nanoseconds now{0};

  void run(const gm::JointTrajectory& t, double drive = 0.0) {
    for (std::size_t i = 1; i < t.size(); ++i) {
      for (auto s = 1ms; s <= t.period(); s += 1ms) (void)world.scale_adc_counts(now + s);
      now += t.period();
      q = t.samples()[i];
      world.step(now, prim.source_to_base(prim.scoop_in_source(q)), drive);
    }
  }
};

gw::WorldConfig cell(double mass_mg) {
  auto c = gw::WorldConfig::defaults();
  c.initial_mass_mg = mass_mg;
  return c;
}

const Eigen::Vector2d kStart(-2.0, 0.0), kEnd(24.0, 0.0);

double scoop_trial(const gm::Primitives& p, double mass_mg, int piles, std::uint64_t seed) {
  gw::World w(cell(mass_mg), seed);
  Runner r{w, p, p.home_joints()};
  w.step(r.now, p.source_to_base(p.scoop_in_source(r.q)), 0.0);
  // Parallel plough strokes (heel first, as the scrape demonstration) toward the wall
  // point the scoop stroke will cross.
  for (int i = 0; i < piles; ++i) {
    const double y = piles == 1 ? 0.0 : -8.0 + 16.0 * i / (piles - 1);
    r.run(p.scrape(r.q, {-20.0, y}, {6.0, 0.3 * y}, 50.0));
  }
  r.run(p.scoop(r.q, kStart, kEnd, 25.0));
  r.run(p.level_and_hold(r.q, 0.5));
  return w.mass_in_scoop_mg();
}

std::pair<double, double> pour_trial(const gm::Primitives& p, double angle_deg, double accel_factor,
                                     std::uint64_t seed) {
  gw::World w(cell(8000.0), seed);
  Runner r{w, p, p.home_joints()};
  w.step(r.now, p.source_to_base(p.scoop_in_source(r.q)), 0.0);
  r.run(p.scoop(r.q, kStart, kEnd, 25.0));
  r.run(p.level_and_hold(r.q, 0.5));
  const double before = w.mass_in_scoop_mg();
  r.run(p.bulk_pour(r.q, angle_deg, accel_factor));
  return {before, before - w.mass_in_scoop_mg()};
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int trials = argc > 1 ? std::atoi(argv[1]) : 6;
    const auto p = gm::Primitives::load_default();
    std::vector<gw::CalibrationRow> rows;
    auto add = [&](const char* what, const char* paper, auto&& f) {
      gw::CalibrationRow row{what, paper, 0, 0, {}};
      try {
        for (int i = 0; i < trials; ++i)
          row.trials_mg.push_back(f(static_cast<std::uint64_t>(1 + i)));
        rows.push_back(row);
      } catch (const std::exception& e) {  // a planning error of the primitive: say so
        std::printf("%s: not run, the primitive failed: %s\n", what, e.what());
      }
    };
    add("primitive scoop from 1000 mg", "8-11 mg (Table 1)",
        [&](auto s) { return scoop_trial(p, 1000, 0, s); });
    add("primitive scoop from 3000 mg", "120-140 mg (Table 1)",
        [&](auto s) { return scoop_trial(p, 3000, 0, s); });
    add("primitive scoop from 2000 mg", "-", [&](auto s) { return scoop_trial(p, 2000, 0, s); });
    add("... after 3 primitive scrapes", "about 120 mg possible (Fig. 7)",
        [&](auto s) { return scoop_trial(p, 2000, 3, s); });
    add("in scoop before the pour (from 8000 mg)", "420-660 mg (Table 2)",
        [&](auto s) { return pour_trial(p, 30, 0.4, s).first; });
    for (double angle : {30.0, 40.0, 50.0, 80.0}) {
      static char label[64];
      std::snprintf(label, sizeof label, "bulk_pour %.0f deg, accel factor 0.4", angle);
      add(label, angle < 79 ? "45-120 mg (Table 2)" : "all (> 80 deg)",
          [&](auto s) { return pour_trial(p, angle, 0.4, s).second; });
    }
    std::printf("%s", gw::format_calibration(rows).c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "world_calibrate_primitives: %s\n", e.what());
    return 1;
  }
}
