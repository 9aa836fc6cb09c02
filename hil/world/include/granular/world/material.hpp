#pragma once
// Material presets: every number that makes one granular material behave differently from
// another in the simulated world. Presets are YAML files in hil/world/materials/ (one per
// material, every key carries its unit in its name and is documented in the file).
#include <array>
#include <string>
#include <vector>

namespace granular::world {

struct MaterialPreset {
  std::string name;
  std::string description;

  // Bulk properties.
  double bulk_density_mg_per_mm3 = 1.5;  ///< mass per volume of the poured bulk
  double repose_angle_deg = 32.0;        ///< steepest stable slope of the height field
  double grain_mass_mg = 0.015;          ///< one grain: the quantum of flow out of the scoop

  // The blade against the material.
  // The lip cuts a grain's size below its edge (a grain reaching above the edge is dragged),
  // never below the film a blade leaves on the floor: cut height = max(floor_film_mm,
  // lip height - grain_diameter_mm).
  double grain_diameter_mm = 0.21;     ///< typical grain (or clump) size
  double floor_film_mm = 0.01;         ///< what a blade dragged along the floor leaves
  double side_spill_fraction = 0.05;   ///< share of swept material spilled past the blade ends
  double capture_max_fraction = 0.3;   ///< best share of on-blade material kept at lift-off
  double capture_thin_layer_mm = 0.4;  ///< kept share *= t^3 / (t^3 + this^3), t = on-blade volume
                                       ///< / swept area: thin layers slide off
  double capture_optimal_pitch_deg = 25.0;   ///< pitch at which capture is best
  double capture_pitch_width_deg = 50.0;     ///< capture falls to zero this far from the optimum
  double capture_speed_ref_mm_per_s = 80.0;  ///< capture halves at this blade speed
  double capture_noise_cv = 0.25;            ///< coefficient of variation of the kept mass

  // Flow out of the scoop.
  double onset_empty_deg = 35.0;    ///< tilt at which a nearly empty scoop starts to pour
  double onset_full_deg = 20.0;     ///< tilt at which a full scoop starts to pour
  double flow_rate_per_s = 6.3e-4;  ///< rate constant k: rate = k * m * excess_deg^p * ...
  double flow_exponent = 2.5;       ///< p in the rate law
  double flow_accel_gain_per_deg_per_s2 = 0.002;  ///< rate factor (1 + gain * |angular accel|)
  double retention_full_tilt_deg = 35.0;  ///< up to this tilt the scoop can hold its capacity
  double retention_zero_tilt_deg = 80.0;  ///< from this tilt it holds nothing (linear between)
  double spill_time_s = 0.1;              ///< contents above what the tilt can hold leave this fast
  double pour_noise_cv = 0.06;            ///< per-pour multiplicative noise on the rate
  double vibration_onset_drop_deg = 12.0;     ///< onset lowered by this at full drive
  double vibration_rate_gain = 0.5;           ///< rate factor (1 + gain * drive) when flowing
  double consolidation_onset_gain_deg = 3.0;  ///< consolidated material pours this much later
  double consolidation_time_s = 1.5;          ///< time constant of consolidation at full drive

  // Appearance in the camera.
  std::array<double, 3> colour_bgr{140.0, 180.0, 200.0};  ///< 0..255 per channel
  double camera_h0_mm = 0.15;                             ///< coverage alpha = 1 - exp(-h / h0)

  /// Throws std::invalid_argument naming the first field out of its physical range.
  void validate() const;
};

/// Loads a preset from a YAML file. Every key is required. Throws std::invalid_argument
/// (with the file name and the key) when the file is missing, malformed or a value is out
/// of range.
MaterialPreset load_material_preset_file(const std::string& path);

/// Loads a preset by name ("silica_sand_70mesh", ...) from the materials directory:
/// $GRANULAR_MATERIALS_DIR if set, else data_directory()/materials (host/common).
/// "heldout/NAME" names a held-out preset (the directory's heldout/ folder: presets no test
/// and no tuning uses, only the held-out bench). Any other name that contains '/' or ends
/// in ".yaml" is taken as a path. Throws std::invalid_argument.
MaterialPreset load_material_preset(const std::string& name_or_path);

/// Names of the presets in the materials directory, sorted (not the held-out ones).
std::vector<std::string> material_preset_names();
/// The held-out presets as load_material_preset names them ("heldout/NAME"), sorted.
std::vector<std::string> heldout_material_preset_names();

/// The directory load_material_preset() searches.
std::string materials_directory();

/// The default material: load_material_preset("silica_sand_70mesh").
MaterialPreset default_material();

}  // namespace granular::world
