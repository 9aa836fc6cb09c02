#include "granular/world/material.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "granular/common/data_directory.hpp"

namespace granular::world {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("material preset: " + what);
}

double get(const YAML::Node& root, const std::string& file, const char* key) {
  const YAML::Node n = root[key];
  if (!n) throw std::invalid_argument("material file " + file + ": missing key '" + key + "'");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument("material file " + file + ": key '" + key + "' is not a number");
  }
}

}  // namespace

void MaterialPreset::validate() const {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto frac = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  require(!name.empty(), "name is empty");
  require(finite_pos(bulk_density_mg_per_mm3), "bulk_density_mg_per_mm3 must be > 0");
  require(repose_angle_deg > 5.0 && repose_angle_deg < 70.0, "repose_angle_deg must be in (5, 70)");
  require(finite_pos(grain_mass_mg) && grain_mass_mg < 10.0, "grain_mass_mg must be in (0, 10)");
  require(std::isfinite(grain_diameter_mm) && grain_diameter_mm >= 0.0 && grain_diameter_mm < 5.0,
          "grain_diameter_mm must be in [0, 5)");
  require(std::isfinite(floor_film_mm) && floor_film_mm >= 0.0 && floor_film_mm < 2.0,
          "floor_film_mm must be in [0, 2)");
  require(frac(side_spill_fraction), "side_spill_fraction must be in [0, 1]");
  require(frac(capture_max_fraction), "capture_max_fraction must be in [0, 1]");
  require(finite_pos(capture_thin_layer_mm), "capture_thin_layer_mm must be > 0");
  require(std::isfinite(capture_optimal_pitch_deg), "capture_optimal_pitch_deg must be finite");
  require(finite_pos(capture_pitch_width_deg), "capture_pitch_width_deg must be > 0");
  require(finite_pos(capture_speed_ref_mm_per_s), "capture_speed_ref_mm_per_s must be > 0");
  require(capture_noise_cv >= 0.0 && capture_noise_cv < 2.0, "capture_noise_cv must be in [0, 2)");
  require(onset_full_deg > 0.0 && onset_full_deg <= onset_empty_deg && onset_empty_deg < 90.0,
          "need 0 < onset_full_deg <= onset_empty_deg < 90");
  require(finite_pos(flow_rate_per_s), "flow_rate_per_s must be > 0");
  require(flow_exponent >= 0.5 && flow_exponent <= 5.0, "flow_exponent must be in [0.5, 5]");
  require(flow_accel_gain_per_deg_per_s2 >= 0.0, "flow_accel_gain_per_deg_per_s2 must be >= 0");
  require(retention_full_tilt_deg > 0.0 && retention_full_tilt_deg < retention_zero_tilt_deg &&
              retention_zero_tilt_deg <= 100.0,
          "need 0 < retention_full_tilt_deg < retention_zero_tilt_deg <= 100");
  require(finite_pos(spill_time_s), "spill_time_s must be > 0");
  require(pour_noise_cv >= 0.0 && pour_noise_cv < 2.0, "pour_noise_cv must be in [0, 2)");
  require(vibration_onset_drop_deg >= 0.0 && vibration_onset_drop_deg < 60.0,
          "vibration_onset_drop_deg must be in [0, 60)");
  require(vibration_rate_gain >= 0.0, "vibration_rate_gain must be >= 0");
  require(consolidation_onset_gain_deg >= 0.0, "consolidation_onset_gain_deg must be >= 0");
  require(finite_pos(consolidation_time_s), "consolidation_time_s must be > 0");
  for (double c : colour_bgr) require(c >= 0.0 && c <= 255.0, "colour_bgr must be 0..255");
  require(finite_pos(camera_h0_mm), "camera_h0_mm must be > 0");
}

MaterialPreset load_material_preset_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::invalid_argument("material file " + path + ": cannot be read");
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("material file " + path + ": " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument("material file " + path + ": not a YAML map");
  MaterialPreset m;
  m.name = root["name"] ? root["name"].as<std::string>() : "";
  m.description = root["description"] ? root["description"].as<std::string>() : "";
  m.bulk_density_mg_per_mm3 = get(root, path, "bulk_density_mg_per_mm3");
  m.repose_angle_deg = get(root, path, "repose_angle_deg");
  m.grain_mass_mg = get(root, path, "grain_mass_mg");
  m.grain_diameter_mm = get(root, path, "grain_diameter_mm");
  m.floor_film_mm = get(root, path, "floor_film_mm");
  m.side_spill_fraction = get(root, path, "side_spill_fraction");
  m.capture_max_fraction = get(root, path, "capture_max_fraction");
  m.capture_thin_layer_mm = get(root, path, "capture_thin_layer_mm");
  m.capture_optimal_pitch_deg = get(root, path, "capture_optimal_pitch_deg");
  m.capture_pitch_width_deg = get(root, path, "capture_pitch_width_deg");
  m.capture_speed_ref_mm_per_s = get(root, path, "capture_speed_ref_mm_per_s");
  m.capture_noise_cv = get(root, path, "capture_noise_cv");
  m.onset_empty_deg = get(root, path, "onset_empty_deg");
  m.onset_full_deg = get(root, path, "onset_full_deg");
  m.flow_rate_per_s = get(root, path, "flow_rate_per_s");
  m.flow_exponent = get(root, path, "flow_exponent");
  m.flow_accel_gain_per_deg_per_s2 = get(root, path, "flow_accel_gain_per_deg_per_s2");
  m.retention_full_tilt_deg = get(root, path, "retention_full_tilt_deg");
  m.retention_zero_tilt_deg = get(root, path, "retention_zero_tilt_deg");
  m.spill_time_s = get(root, path, "spill_time_s");
  m.pour_noise_cv = get(root, path, "pour_noise_cv");
  m.vibration_onset_drop_deg = get(root, path, "vibration_onset_drop_deg");
  m.vibration_rate_gain = get(root, path, "vibration_rate_gain");
  m.consolidation_onset_gain_deg = get(root, path, "consolidation_onset_gain_deg");
  m.consolidation_time_s = get(root, path, "consolidation_time_s");
  const YAML::Node c = root["colour_bgr"];
  if (!c || !c.IsSequence() || c.size() != 3)
    throw std::invalid_argument("material file " + path +
                                ": colour_bgr must be a list of 3 numbers");
  for (std::size_t i = 0; i < 3; ++i) m.colour_bgr[i] = c[i].as<double>();
  m.camera_h0_mm = get(root, path, "camera_h0_mm");
  try {
    m.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("material file " + path + ": " + e.what());
  }
  return m;
}

std::string materials_directory() {
  if (const char* env = std::getenv("GRANULAR_MATERIALS_DIR"); env != nullptr && *env != '\0')
    return env;
  return (data_directory() / "materials").string();
}

MaterialPreset load_material_preset(const std::string& name_or_path) {
  if (name_or_path.empty()) throw std::invalid_argument("material preset: empty name");
  // "heldout/NAME": a preset of the materials directory's held-out folder, kept out of
  // material_preset_names() (no test and no tuning runs on them; only the held-out bench).
  if (name_or_path.rfind("heldout/", 0) == 0 && !name_or_path.ends_with(".yaml")) {
    const auto path = std::filesystem::path(materials_directory()) / (name_or_path + ".yaml");
    if (std::filesystem::exists(path)) return load_material_preset_file(path.string());
  }
  const bool is_path =
      name_or_path.find('/') != std::string::npos || name_or_path.ends_with(".yaml");
  if (is_path) return load_material_preset_file(name_or_path);
  const auto path = std::filesystem::path(materials_directory()) / (name_or_path + ".yaml");
  if (!std::filesystem::exists(path)) {
    std::string known;
    for (const auto& n : material_preset_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown material preset '" + name_or_path + "' (known: " + known +
                                ")");
  }
  return load_material_preset_file(path.string());
}

namespace {
std::vector<std::string> yaml_stems(const std::filesystem::path& dir, const std::string& prefix) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".yaml") names.push_back(prefix + e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}
}  // namespace

std::vector<std::string> material_preset_names() {
  return yaml_stems(materials_directory(), "");
}

std::vector<std::string> heldout_material_preset_names() {
  return yaml_stems(std::filesystem::path(materials_directory()) / "heldout", "heldout/");
}

MaterialPreset default_material() {
  return load_material_preset("silica_sand_70mesh");
}

}  // namespace granular::world
