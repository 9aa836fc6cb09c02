#pragma once
// The simulated physical world of the cell: the material in the source container (a
// height field), the scoop and what is in it, the target container, the floor (lost
// material), the scale pan under the source container and the camera above it.
//
// The honesty rule: the world's only inputs are step(now, scoop pose, vibration drive).
// It never sees a planner's intent, a primitive, a model or a target mass. The host learns
// the world only through scale_adc_counts() (via the simulated firmware), the camera image
// and the robot's feedback. The "truth" accessors at the end exist for tests and the
// oracle (the evaluation's independent referee) only; nothing on the planner's side may
// call them.
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "granular/common/clock.hpp"
#include "granular/world/camera.hpp"
#include "granular/world/height_field.hpp"
#include "granular/world/initial_state.hpp"
#include "granular/world/material.hpp"
#include "granular/world/scale_model.hpp"
#include "granular/world/scoop_contents.hpp"

namespace granular::world {

/// A cylindrical container: floor centre in the robot base frame (mm), axes parallel to it.
struct ContainerGeometry {
  Eigen::Vector3d floor_centre_in_base_mm;
  double inner_diameter_mm;
  double wall_height_mm;
};

/// The scoop, described in the scoop frame (docs/conventions.md): origin at the centre of
/// the flat floor, +x toward the lip (the open edge and blade), +z up out of the floor.
struct ScoopGeometry {
  double floor_length_mm = 30.0;  ///< the lip is at x = +length/2
  double floor_width_mm = 18.0;   ///< the blade spans y in [-width/2, width/2]
  double wall_height_mm = 8.0;
  double capacity_mm3 = 533.0;  ///< heaped bulk volume it holds (~800 mg of sand)
};

struct WorldConfig {
  MaterialPreset material;  ///< e.g. default_material()
  ContainerGeometry source{{400.0, 0.0, 100.0}, 65.0, 30.0};
  ContainerGeometry target{{300.0, 220.0, 100.0}, 50.0, 40.0};
  /// Further target containers (a rack): target position i >= 1 is rack[i - 1]. Each keeps
  /// what lands in it apart from the others.
  std::vector<ContainerGeometry> rack;
  ScoopGeometry scoop;
  double cell_mm = 0.5;
  InitialLayout initial_layout = InitialLayout::even_layer;
  double initial_mass_mg = 1000.0;
  ScaleConfig scale;
  CameraConfig camera;
  /// Apparent load from robot motion near the pan: this * |scoop acceleration| (m/s^2) *
  /// exp(-distance / 100 mm), times a fresh standard normal each step (mg per m/s^2).
  double motion_coupling_mg_per_m_s2 = 0.05;
  /// A blade pressed below the floor pushes the pan down: this * depth (mg per mm) ...
  double contact_stiffness_mg_per_mm = 2000.0;
  double contact_load_max_mg = 20000.0;  ///< ... up to this.

  /// The built-in cell (docs/conventions.md) with the default material.
  static WorldConfig defaults();
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

class World {
 public:
  /// Builds the initial state from config.initial_layout / initial_mass_mg, deterministic
  /// for `seed`. Throws std::invalid_argument for a bad config.
  World(const WorldConfig& config, std::uint64_t seed);

  /// THE input. Advances the world to `now` with the scoop frame at `scoop_pose_in_base_mm`
  /// and the vibration motor at `vibration_duty_0_1` (held since the previous call).
  /// Call about every 4 ms; longer intervals are handled (sweeps are swept, flows
  /// integrated) but coarser. Throws std::invalid_argument if now goes backwards, the
  /// duty is outside [0, 1] or NaN, or the pose is not finite. A call at the same time as
  /// the previous one only updates the pose.
  void step(Nanoseconds now, const Eigen::Isometry3d& scoop_pose_in_base_mm,
            double vibration_duty_0_1);

  /// A test weight on the scale pan from the next step on (0: none), as a person puts a
  /// calibration weight beside the source container; negative: a hand bears that much of
  /// the pan's load. Not material: no truth changes. Throws std::invalid_argument if not
  /// finite.
  void set_test_weight_mg(double mass_mg);
  [[nodiscard]] double test_weight_mg() const { return test_weight_mg_; }

  /// One raw ADC sample of the scale pan at `now` (signed 24-bit counts):
  /// counts = offset + gain * (load_mg + noise), defaults 50000 counts + 100 counts/mg, where
  /// the load is the empty source container (12000 mg by default) plus its contents.
  /// Times before the last sample do not move the pan back (the state is reused).
  std::int32_t scale_adc_counts(Nanoseconds now);

  /// A camera image of the source container at `now` (see camera.hpp). Does not change
  /// the world; the pixel noise is seeded from the world's seed and `now`.
  [[nodiscard]] cv::Mat render_camera_bgr(Nanoseconds now) const;

  [[nodiscard]] const WorldConfig& config() const { return config_; }

  // ---- Truth: for tests and the oracle only (never for the planner) --------------------
  [[nodiscard]] double mass_in_source_mg() const;  ///< field + a front being pushed
  [[nodiscard]] double mass_in_scoop_mg() const;   ///< contents + material riding the blade
  [[nodiscard]] double mass_in_target_mg() const;  ///< every target container together
  /// Target position `i` (0: `target`, i: rack[i - 1]); throws std::out_of_range.
  [[nodiscard]] double mass_in_target_at_mg(int i) const;
  [[nodiscard]] double mass_lost_mg() const;  ///< fell outside both containers
  [[nodiscard]] double initial_mass_mg() const;
  [[nodiscard]] const HeightField& height_field() const { return field_; }
  [[nodiscard]] const ScoopContents& scoop_contents() const { return contents_; }
  [[nodiscard]] const ScaleModel& scale() const { return scale_; }
  [[nodiscard]] InitialLayout initial_layout() const { return layout_; }
  /// Sum of all the places mass can be, in quanta (equals the initial quanta exactly).
  [[nodiscard]] MassQuanta total_quanta() const;

 private:
  struct Lip {
    Eigen::Vector3d a, b;
  };  // blade ends in the source container frame
  [[nodiscard]] Lip lip_in_source(const Eigen::Isometry3d& pose) const;
  void sweep(const Lip& now_lip, double dt_s, double pitch_deg);
  void release_fronts(const Lip& now_lip, double dt_s);
  void deposit_ahead(MassQuanta q, const Lip& lip, const Eigen::Vector2d& dir, double from_mm,
                     double to_mm);
  void land(MassQuanta q, const Eigen::Vector3d& lip_centre_in_base);
  [[nodiscard]] int nearest_inside_cell(double x_mm, double y_mm) const;

  WorldConfig config_;
  std::uint64_t seed_;
  HeightField field_;
  ScoopContents contents_;
  ScaleModel scale_;
  double test_weight_mg_ = 0.0;
  mutable std::unique_ptr<CameraRenderer> camera_;  // built at the first frame
  std::mt19937_64 rng_, coupling_rng_;
  InitialLayout layout_;
  MassQuanta initial_q_ = 0, target_q_ = 0, lost_q_ = 0;
  std::vector<MassQuanta> rack_q_;  // what each rack container holds

  // The material the blade carries: on it (to be kept or dropped at lift-off) and pushed
  // ahead of it (left as a pile when the blade stops or lifts).
  MassQuanta blade_q_ = 0, plow_q_ = 0;
  double blade_pitch_sum_ = 0.0, blade_speed_sum_ = 0.0, blade_weight_ = 0.0, blade_area_mm2_ = 0.0;
  double stopped_s_ = 0.0;
  Eigen::Vector2d last_dir_{1.0, 0.0};

  // Kinematic history.
  bool have_pose_ = false;
  Nanoseconds last_t_{0};
  Eigen::Isometry3d last_pose_ = Eigen::Isometry3d::Identity();
  Lip last_lip_{};
  double last_tilt_deg_ = 0.0, tilt_rate_deg_s_ = 0.0;
  Eigen::Vector3d last_velocity_mm_s_ = Eigen::Vector3d::Zero();
};

}  // namespace granular::world
