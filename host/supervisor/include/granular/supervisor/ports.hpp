#pragma once
// The supervisor's view of the cell: small ports it drives, so the dispensing method can be
// unit-tested with fakes and run unchanged on the in-process simulated cell, the HIL rig and
// a real cell. Adapters from the real components (EndEffectorClient, the EGM client with the
// motion primitives, the camera with perception, the GPR models) implement them.
//
// Every call blocks in the cell's Clock (never in wall time of its own) and throws
// granular::CellFault when the cell fails (timeout, refused command, fault reported).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "granular/common/clock.hpp"
#include "granular/common/errors.hpp"

namespace granular::supervisor {

/// A point on the source container's floor, container frame (mm).
struct PointMm {
  double x_mm = 0.0;
  double y_mm = 0.0;
};

/// A pile-building scrape: the blade moves from `from` to `to` along the floor.
struct Stroke {
  PointMm from;
  PointMm to;
};

/// The scooping tool path: from the material's centroid toward the container edge.
struct ScoopPath {
  PointMm start;
  PointMm end;
};

/// Bulk-pour parameters (the paper's joint angle and acceleration factor).
struct PourParams {
  double angle_deg = 0.0;
  double accel_factor = 0.0;
};

/// The scale under the source container and the scoop's vibration motor (the end-effector
/// board).
class ScalePort {
 public:
  virtual ~ScalePort() = default;
  /// Waits until the reading is stable (the board's stable flag) and returns the net mass on
  /// the pan, mg. Throws CellFault if it does not settle within the board's timeout.
  virtual double settled_mass_mg() = 0;
  /// Sets the scale's zero to the present load (the board's tare), after settling.
  virtual void tare() = 0;
  /// Starts the vibration motor at `duty_0_1` for `duration`; returns at once, the board
  /// stops the motor itself. Throws CellFault if the board refuses.
  virtual void start_vibration(double duty_0_1, Nanoseconds duration) = 0;
  virtual void stop_vibration() = 0;
};

/// A motion the robot cannot plan (unreachable, would touch a container): nothing moved.
/// The supervisor may choose another stroke; elsewhere it is a cell fault.
class PlanningRefused : public CellFault {
 public:
  using CellFault::CellFault;
};

/// How a scoop dives: at the pitch that captures most (`capture`), or shallower so that a
/// part-full scoop does not pour out the load it carries (`keep_load`: a thin source's
/// re-scoops gathering toward the target; it takes more than a capture dive would keep), or
/// as an empty scoop into a pile the strokes built (`pile`: it fills far more than on a
/// layer, and a fuller scoop starts to pour at a lower tilt). The robot adapter's settings
/// give each dive its pitch.
enum class ScoopDive { capture, keep_load, pile };

/// Why a motion was refused (it cannot be planned; nothing moved), or nullopt: it ran.
using Refusal = std::optional<std::string>;

/// The robot with the scoop, driven by motion primitives planned in the container frame.
/// Every primitive ends with the scoop level at the home pose above the source container
/// unless it says otherwise. Every motion throws PlanningRefused when it cannot be planned
/// (nothing moved) and CellFault when the robot fails; the try_* forms, for callers that go
/// on to another candidate, return the refusal instead of throwing it.
class RobotPort {
 public:
  virtual ~RobotPort() = default;
  /// stroke(), reporting a refusal instead of throwing PlanningRefused. Throws CellFault.
  /// The default runs stroke() and reports its PlanningRefused; adapters that plan
  /// without exceptions override it.
  virtual Refusal try_stroke(const Stroke& stroke) {
    return refusal_of([&] { this->stroke(stroke); });
  }
  /// scoop(), reporting a refusal instead of throwing it (as try_stroke()).
  virtual Refusal try_scoop(const ScoopPath& path, ScoopDive dive) {
    return refusal_of([&] { scoop(path, dive); });
  }
  /// pour(), reporting a refusal instead of throwing it (as try_stroke()).
  virtual Refusal try_pour(const PourParams& params) {
    return refusal_of([&] { pour(params); });
  }
  /// Moves to the home pose (scoop level above the source).
  virtual void go_home() = 0;
  /// One pile-building scrape along `stroke`.
  virtual void stroke(const Stroke& stroke) = 0;
  /// Scoops along `path` and lifts the scoop level above the source.
  virtual void scoop(const ScoopPath& path, ScoopDive dive) = 0;
  /// Bulk pour over the source: tilts to params.angle_deg with params.accel_factor and back.
  virtual void pour(const PourParams& params) = 0;
  /// Fine-tuning shake over the source: tilts to `tilt_deg`, holds for `hold` (the caller
  /// runs the vibration meanwhile) and returns level.
  virtual void tilt_and_hold(double tilt_deg, Nanoseconds hold) = 0;
  /// Holds the scoop still at the home pose for `hold` (consolidation).
  virtual void hold(Nanoseconds hold) = 0;
  /// Moves over the target container, empties the scoop into it, and returns home.
  virtual void transfer_to_target() = 0;
  /// Empties the scoop into the source container and returns home (crash recovery).
  virtual void empty_into_source() = 0;

 protected:
  /// Runs `motion`; its PlanningRefused becomes the refusal (the default try_* forms).
  template <class Motion>
  static Refusal refusal_of(Motion&& motion) {
    try {
      motion();
    } catch (const PlanningRefused& e) {
      return e.what();
    }
    return std::nullopt;
  }
};

/// What the view's mass map says about one scoop path before the scoop (perception's
/// scoop_inputs): the seen scoop model's inputs beside the pile score.
struct SeenInputs {
  double swept_mg = 0.0;             ///< mass on the band the blade sweeps
  double lip_height_mm = 0.0;        ///< material height under the lip where it dives in
  double path_in_material_mm = 0.0;  ///< the path's length through material
};

/// What the camera and perception make of the source container.
struct SceneAssessment {
  double score = 0.0;             ///< distribution score: higher = material more gathered
  double covered_fraction = 0.0;  ///< fraction of the floor the material covers
  ScoopPath scoop_path;           ///< where to scoop
  std::vector<Stroke> strokes;    ///< candidate pile-building strokes, best first
  /// The seen inputs of scoop_path (the supervisor fills them for the path it settles on);
  /// none from a perception without a mass map.
  std::optional<SeenInputs> seen;
};

/// The camera with the perception pipeline.
/// One frame as perception analysed it, drawn with perception's overlay (floor circle,
/// material outline, clusters, scooping path, strokes), for an operator's live view. Only
/// what the camera saw and what perception made of it: never the simulated world's truth.
struct PerceivedFrame {
  std::vector<std::uint8_t> png;  ///< the overlaid image, PNG-encoded
  int width_px = 0;
  int height_px = 0;
  double score = 0.0;             ///< the distribution score of this analysis
  double covered_fraction = 0.0;  ///< of the floor, [0, 1]
};
/// Called on the cell's thread after each analysis; must not block for long.
using FrameSink = std::function<void(const PerceivedFrame&)>;

class PerceptionPort {
 public:
  virtual ~PerceptionPort() = default;
  /// Hands every frame analysed from now on, overlaid, to `sink` (empty: none, the
  /// default: no frame is drawn or encoded). A perception without images ignores it.
  virtual void set_frame_sink(const FrameSink& sink) { (void)sink; }
  /// Captures an image and analyses it, given the mass on the scale.
  /// Throws CellFault if the camera fails.
  virtual SceneAssessment assess(double source_mass_mg) = 0;
  /// The same with the pile point fixed: the candidate strokes are the ones that gather
  /// onto `pile_point` (a sequence, in execution order; perception's own wall point when
  /// none is given). By default assess(): a perception without gathering strokes.
  virtual SceneAssessment assess_toward(double source_mass_mg,
                                        const std::optional<PointMm>& pile_point) {
    (void)pile_point;
    return assess(source_mass_mg);
  }
  /// The seen inputs of `path` on the latest assessment's mass map (no new image); none by
  /// default (a perception without a mass map) or before any assessment.
  virtual std::optional<SeenInputs> seen_along(const ScoopPath& path) {
    (void)path;
    return std::nullopt;
  }
};

/// A model prediction: mean and standard deviation, mg.
struct Prediction {
  double mean_mg = 0.0;
  double sd_mg = 0.0;
};

/// The inputs of one scoop as the view offers them: the paper's (score, container mass) and
/// the seen inputs of its path when perception has them.
struct ScoopView {
  double score = 0.0;
  double container_mg = 0.0;
  std::optional<SeenInputs> seen;
};

/// Scooping: distribution score and container mass (and, for a model that sees, the path's
/// seen inputs) -> scooped mass.
class ScoopModel {
 public:
  virtual ~ScoopModel() = default;
  /// False until it has been fitted to enough trials to be used.
  [[nodiscard]] virtual bool ready() const = 0;
  [[nodiscard]] virtual Prediction predict(double score, double container_mg) const = 0;
  /// The inverse with the container mass fixed: the score whose prediction is `desired_mg`
  /// with the least uncertainty (clamped to the scores it has seen).
  [[nodiscard]] virtual double score_for(double desired_mg, double container_mg) const = 0;
  /// Online update with one new observation.
  virtual void add(double score, double container_mg, double scooped_mg) = 0;
  /// The view the next plans start from (the latest assessment). A model on seen inputs
  /// predicts a score the strokes are yet to build from it: predict() and score_for() then
  /// move its seen inputs with the score from this view. By default ignored.
  virtual void set_view(const ScoopView& view) { (void)view; }
  /// The prediction for a scoop of exactly these inputs (a held-out trial, the view as
  /// assessed). By default predict(score, container_mg).
  [[nodiscard]] virtual Prediction predict_inputs(const ScoopView& in) const {
    return predict(in.score, in.container_mg);
  }
  /// add() with the seen inputs. By default add(score, container_mg, scooped_mg).
  virtual void add_inputs(const ScoopView& in, double scooped_mg) {
    add(in.score, in.container_mg, scooped_mg);
  }
};

/// Bulk pouring: angle, acceleration and in-scoop mass -> poured mass.
class PourModel {
 public:
  virtual ~PourModel() = default;
  [[nodiscard]] virtual bool ready() const = 0;
  [[nodiscard]] virtual Prediction predict(const PourParams& params, double inscoop_mg) const = 0;
  /// The inverse with the in-scoop mass fixed: parameters whose prediction is
  /// `desired_pour_mg` with the least uncertainty, within the primitive's bounds.
  [[nodiscard]] virtual PourParams params_for(double desired_pour_mg, double inscoop_mg) const = 0;
  virtual void add(const PourParams& params, double inscoop_mg, double poured_mg) = 0;
};

/// The world's truth, offered only by the simulated cell: the oracle strategy's input and
/// the true_dispensed_mg of a result. Never used by the gpr or baseline decisions.
class TruthProbe {
 public:
  virtual ~TruthProbe() = default;
  [[nodiscard]] virtual double in_source_mg() const = 0;
  [[nodiscard]] virtual double in_scoop_mg() const = 0;
  [[nodiscard]] virtual double in_target_mg() const = 0;
  /// What target container `position` of the rack holds (in_target_mg() is all of them);
  /// nullopt for a position the world does not have.
  [[nodiscard]] virtual std::optional<double> in_target_at_mg(int position) const {
    if (position == 0) return in_target_mg();
    return std::nullopt;
  }
};

/// Everything the supervisor drives. Non-owning.
struct CellPorts {
  ScalePort* scale = nullptr;
  RobotPort* robot = nullptr;
  PerceptionPort* perception = nullptr;
  ScoopModel* scoop_model = nullptr;
  PourModel* pour_model = nullptr;
  TruthProbe* truth = nullptr;  ///< null on a real cell
};

}  // namespace granular::supervisor
