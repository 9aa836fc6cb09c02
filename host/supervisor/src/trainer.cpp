#include "granular/supervisor/trainer.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granular/supervisor/scoop_geometry.hpp"
#include "granular/supervisor/session.hpp"

namespace granular::supervisor {

Trainer::Trainer(Clock& clock, CellConfig cell, CellPorts ports, store::TrialStore& store,
                 SupervisorSettings settings)
    : clock_(clock), cell_(std::move(cell)), ports_(ports), store_(store), settings_(settings) {
  if (!ports_.scale || !ports_.robot || !ports_.perception)
    throw std::invalid_argument("Trainer: scale, robot and perception ports are required");
}

void Trainer::record(double started_s, const store::TrialData& data) {
  store_.add_trial(store::TrialRecord{{.cell = cell_.name,
                                       .material = cell_.material.name,
                                       .training = true,
                                       .started_s = started_s,
                                       .duration_s = clock_.now_s() - started_s},
                                      data});
  ++added_;
}

int Trainer::run_cycle(std::mt19937_64& rng) {
  const int before = added_;
  ScalePort& scale = *ports_.scale;
  RobotPort& robot = *ports_.robot;
  robot.go_home();
  const double container_mg = scale.settled_mass_mg();
  SceneAssessment scene = ports_.perception->assess(container_mg);

  std::uniform_int_distribution<int> stroke_count(0,
                                                  std::max(0, cell_.limits.max_pile_strokes / 2));
  const int strokes = stroke_count(rng);
  for (int i = 0; i < strokes && !scene.strokes.empty(); ++i) {
    const double started = clock_.now_s();
    const double score_before = scene.score;
    if (robot.try_stroke(scene.strokes.front())) {
      scene.strokes.erase(scene.strokes.begin());  // refused, unreachable: nothing moved
      continue;
    }
    scene = ports_.perception->assess(container_mg);
    record(started, store::StrokeTrial{.score_before = score_before,
                                       .container_mg = container_mg,
                                       .score_after = scene.score});
  }

  double started = clock_.now_s();
  ScoopPath scooped_path = scene.scoop_path;
  // A hardware cell's source persists from cycle to cycle: each scoop strips the band it
  // sweeps, and the path perception plans (from the material's centroid to the wall) barely
  // moves, so the scoops come up emptier cycle after cycle (on the rig 79, 30, 30 mg, then
  // under 3 mg from a 3500 mg source). Turn the path about the container's centre by a random
  // angle so each cycle sweeps fresh material (a turn the arm refuses: another one). The
  // simulated cell starts every cycle on a fresh world and keeps the planned path.
  bool scooped = false;
  if (!cell_.simulated()) {
    std::uniform_real_distribution<double> turn_rad(0.0, 2.0 * std::numbers::pi);
    for (int attempt = 0; attempt < 6 && !scooped; ++attempt) {
      const double a = turn_rad(rng);
      const auto turned = [a](const PointMm& p) {
        return PointMm{p.x_mm * std::cos(a) - p.y_mm * std::sin(a),
                       p.x_mm * std::sin(a) + p.y_mm * std::cos(a)};
      };
      const ScoopPath path{turned(scene.scoop_path.start), turned(scene.scoop_path.end)};
      if (!robot.try_scoop(path, ScoopDive::capture)) {
        scooped_path = path;
        scooped = true;
      }
    }
  }
  if (!scooped && robot.try_scoop(scooped_path, ScoopDive::capture)) {
    // Refused, a path that meets the wall at a slant: the same end straight in, as the
    // supervisor does (if that is refused too, the cycle ends in a cell fault; nothing moved).
    scooped_path = radial_path(scene.scoop_path, settings_.pinned_min_path_mm);
    robot.scoop(scooped_path, ScoopDive::capture);
  }
  // The seen inputs of the path scooped, on the view it was planned on.
  const std::optional<SeenInputs> seen = ports_.perception->seen_along(scooped_path);
  double inscoop = container_mg - scale.settled_mass_mg();
  record(started, with_seen(store::ScoopTrial{.score = scene.score,
                                              .container_mg = container_mg,
                                              .inscoop_before_mg = 0.0,
                                              .scooped_mg = inscoop},
                            seen));

  scale.start_vibration(settings_.consolidate_duty, settings_.consolidate_duration);
  robot.hold(settings_.consolidate_duration);

  if (inscoop > 1.0) {
    std::uniform_real_distribution<double> angle(settings_.pour_angle_min_deg,
                                                 settings_.pour_angle_max_deg);
    std::uniform_real_distribution<double> accel(settings_.pour_accel_min,
                                                 settings_.pour_accel_max);
    // A pour the robot cannot plan from where this scoop ended (its wrist would change
    // configuration on the way) moved nothing: draw other parameters, at most 4 times.
    PourParams p{};
    bool poured = false;
    for (int attempt = 0; attempt < 4 && !poured; ++attempt) {
      p = PourParams{angle(rng), accel(rng)};
      started = clock_.now_s();
      poured = !robot.try_pour(p);  // refused: nothing moved
    }
    if (!poured) {
      robot.empty_into_source();
      return added_ - before;
    }
    const double after = container_mg - scale.settled_mass_mg();
    record(started, store::PourTrial{.angle_deg = p.angle_deg,
                                     .accel_factor = p.accel_factor,
                                     .inscoop_mg = inscoop,
                                     .poured_mg = inscoop - after});
    inscoop = after;
  }
  std::uniform_real_distribution<double> tilt(settings_.shake_tilt_start_deg - 6.0,
                                              settings_.shake_tilt_start_deg + 10.0);
  for (int i = 0; i < 2 && inscoop > 1.0; ++i) {
    const double tilt_deg = tilt(rng);
    started = clock_.now_s();
    scale.start_vibration(settings_.shake_duty, settings_.shake_hold);
    robot.tilt_and_hold(tilt_deg, settings_.shake_hold);
    const double after = container_mg - scale.settled_mass_mg();
    record(started, store::ShakeTrial{
                        .tilt_deg = tilt_deg,
                        .duty = settings_.shake_duty,
                        .duration_ms =
                            std::chrono::duration<double, std::milli>(settings_.shake_hold).count(),
                        .inscoop_mg = inscoop,
                        .removed_mg = inscoop - after});
    inscoop = after;
  }
  robot.empty_into_source();
  return added_ - before;
}

}  // namespace granular::supervisor
