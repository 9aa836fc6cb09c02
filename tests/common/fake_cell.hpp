#pragma once
// A small stand-in cell for the supervisor's unit tests: simple seeded physics behind the
// ports, on a VirtualClock. Not the world model (hil/world); just enough to exercise the
// decisions: scoops scale with score and container mass, pours with angle, shakes with tilt.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "granular/common/angles.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/ports.hpp"
#include "granular/supervisor/session.hpp"

namespace fake {

using namespace std::chrono_literals;
using granular::Nanoseconds;
namespace gsv = granular::supervisor;

inline double scoop_mean_mg(double score, double container_mg) {
  return 0.0085 * container_mg * score;
}
inline double pour_fraction(const gsv::PourParams& p) {
  return std::clamp((p.angle_deg - 30.0) / 50.0, 0.0, 1.0) * p.accel_factor;
}

class FakeCell : public gsv::ScalePort,
                 public gsv::RobotPort,
                 public gsv::PerceptionPort,
                 public gsv::TruthProbe {
 public:
  FakeCell(granular::VirtualClock& clock, double source_mg, double score, unsigned seed)
      : clock_(clock), source_(source_mg), score_(score), rng_(seed) {}

  // ScalePort
  double settled_mass_mg() override {
    clock_.sleep_for(1500ms);
    return source_ + noise_(rng_);
  }
  void tare() override { ++tares; }
  void start_vibration(double, Nanoseconds) override { ++vibrations; }
  void stop_vibration() override {}

  // RobotPort
  void go_home() override { move(2s); }
  void stroke(const gsv::Stroke& st) override {
    inscoop_at_strokes.push_back(scoop_);
    stroke_ends.push_back(st.to);
    strokes_made.push_back(st);
    move(4s);
    if (stroke_score_gains.empty()) {
      score_ = std::min(6.0, score_ + 0.7);
    } else {
      score_ += stroke_score_gains[std::min(strokes_made.size(), stroke_score_gains.size()) - 1];
    }
  }
  void scoop(const gsv::ScoopPath& path, gsv::ScoopDive dive) override {
    scoop_dives.push_back(dive);
    if (refuse_scoop && refuse_scoop(path))
      throw gsv::PlanningRefused("fake: cannot plan this scoop");
    scoop_paths.push_back(path);
    move(6s);
    std::lognormal_distribution<double> factor(0.0, scoop_cv);
    const double share = scoop_ > 0.0 ? rescoop_factor : 1.0;
    const double amount = std::min(source_, share * scoop_mean_mg(score_, source_) * factor(rng_));
    source_ -= amount;
    scoop_ += amount;
    score_ = std::max(0.5, score_ - 1.0);
  }
  void pour(const gsv::PourParams& p) override {
    move(4s);
    std::normal_distribution<double> n(0.0, pour_sd);
    const double poured = std::clamp(scoop_ * pour_fraction(p) * pour_bias + n(rng_), 0.0, scoop_);
    scoop_ -= poured;
    source_ += poured;
  }
  void tilt_and_hold(double tilt_deg, Nanoseconds hold) override {
    move(hold + 1s);
    std::uniform_real_distribution<double> u(0.5, 1.5);
    const double hold_s = std::chrono::duration<double>(hold).count();
    const double removed =
        std::min(scoop_, std::max(0.0, tilt_deg - onset_deg) * 0.3 * hold_s * u(rng_));
    scoop_ -= removed;
    source_ += removed;
    max_tilt_seen = std::max(max_tilt_seen, tilt_deg);
  }
  void hold(Nanoseconds d) override { move(d); }
  void transfer_to_target() override {
    move(5s);
    ++transfers;
    if (wall_point_turns_at_transfer) wall_point_ = {-wall_point_.y_mm, wall_point_.x_mm};
    target_ += scoop_;
    scoop_ = 0;
  }
  void empty_into_source() override {
    move(3s);
    ++empties;
    source_ += scoop_;
    scoop_ = 0;
  }

  // PerceptionPort
  gsv::SceneAssessment assess(double) override {
    clock_.sleep_for(300ms);
    ++assessments;
    gsv::SceneAssessment s;
    s.score = score_;
    s.covered_fraction = 0.5;
    // The wall point nearest the material's main centroid ends the path and the strokes.
    s.scoop_path = {{0, 0}, wall_point_};
    // Strokes from eight places around the floor toward it (the clusters' places shift a
    // little with each scoop); or the same single stroke every time.
    if (one_stroke_only) {
      s.strokes = {{{-0.8 * wall_point_.x_mm + 0.2 * wall_point_.y_mm,
                     -0.8 * wall_point_.y_mm + 0.2 * wall_point_.x_mm},
                    wall_point_}};
    } else {
      for (int k = 0; k < 8; ++k) {
        const double a = granular::deg_to_rad_stepwise(
            45.0 * k + 20.0 * static_cast<double>(scoop_paths.size()));
        s.strokes.push_back({{-22.0 * std::cos(a), -22.0 * std::sin(a)}, wall_point_});
      }
    }
    return s;
  }

  // TruthProbe
  double in_source_mg() const override { return source_; }
  double in_scoop_mg() const override { return scoop_; }
  double in_target_mg() const override { return target_; }

  gsv::CellPorts ports() {
    gsv::CellPorts p;
    p.scale = this;
    p.robot = this;
    p.perception = this;
    p.truth = this;
    return p;
  }

  /// The score each stroke adds, in order (the last repeats); empty: +0.7 up to 6.
  std::vector<double> stroke_score_gains;
  int motions = 0, tares = 0, vibrations = 0, empties = 0, assessments = 0, transfers = 0;
  std::vector<gsv::ScoopPath> scoop_paths;  ///< every scoop executed
  std::vector<gsv::ScoopDive> scoop_dives;  ///< how each scoop dived
  std::vector<double> inscoop_at_strokes;   ///< what the scoop held at each pile stroke
  std::vector<gsv::PointMm> stroke_ends;    ///< where each pile stroke ended
  /// Each transfer turns the wall point perception sees by 90 degrees (what is left lies
  /// elsewhere: the scoops took the material near the old one).
  bool wall_point_turns_at_transfer = false;
  /// Perception proposes one and the same stroke every time (a cluster that stays put).
  bool one_stroke_only = false;
  std::vector<gsv::Stroke> strokes_made;                    ///< every pile stroke, as commanded
  std::function<bool(const gsv::ScoopPath&)> refuse_scoop;  ///< true: PlanningRefused
  double max_tilt_seen = 0;
  double rescoop_factor = 1.0;  ///< what a scoop into a part-full scoop takes, relative
  double scoop_cv = 0.2, pour_sd = 1.5, pour_bias = 1.0, onset_deg = 20.0;
  void put_in_scoop(double mg) {
    source_ -= mg;
    scoop_ += mg;
  }

 private:
  void move(Nanoseconds d) {
    ++motions;
    clock_.sleep_for(d);
  }
  granular::VirtualClock& clock_;
  double source_, score_, scoop_ = 0, target_ = 0;
  gsv::PointMm wall_point_{25, 0};
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 0.02};
};

/// Models that know the fake physics (with honest uncertainty).
class FakeScoopModel : public gsv::ScoopModel {
 public:
  bool ready() const override { return is_ready; }
  gsv::Prediction predict(double score, double container_mg) const override {
    const double m = scoop_mean_mg(score, container_mg);
    return {m, 0.2 * m + 1.0};
  }
  double score_for(double desired_mg, double container_mg) const override {
    return std::clamp(desired_mg / (0.0085 * container_mg), 0.5, 6.0);
  }
  void add(double, double, double) override { ++added; }
  bool is_ready = true;
  int added = 0;
};

class FakePourModel : public gsv::PourModel {
 public:
  bool ready() const override { return true; }
  gsv::Prediction predict(const gsv::PourParams& p, double inscoop_mg) const override {
    return {inscoop_mg * pour_fraction(p), 1.5};
  }
  gsv::PourParams params_for(double desired_mg, double inscoop_mg) const override {
    const double fraction = std::clamp(desired_mg / std::max(inscoop_mg, 1e-9) / 0.5, 0.0, 1.0);
    known_at_plan.push_back(added);
    return {30.0 + 50.0 * fraction, 0.5};
  }
  void add(const gsv::PourParams&, double, double) override { ++added; }
  int added = 0;
  mutable std::vector<int> known_at_plan;  ///< how many pours the model had taken at each plan
};

/// The stand-in models as a ModelSet: ready once the store holds 3 scoop trials of the cell
/// and material (refit), counting the refits.
class FakeModels : public gsv::ModelSet {
 public:
  gsv::ScoopModel& scoop() override { return scoop_; }
  gsv::PourModel& pour() override { return pour_; }
  void refit(const granular::store::TrialStore& store, const std::string& cell,
             const std::string& material) override {
    scoop_.is_ready = store.trial_count(granular::store::TrialKind::scoop, cell, material) >= 3;
    ++refits;
  }
  FakeScoopModel scoop_;
  FakePourModel pour_;
  int refits = 0;
};

}  // namespace fake
