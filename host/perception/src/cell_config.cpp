// The camera and material sections of a cell file.
#include "granular/perception/cell_config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::perception {
namespace {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw UsageError(fmt::format("cell file {}: {}", file.string(), what));
}

void reject_unknown_keys(const std::filesystem::path& file, const YAML::Node& section,
                         const std::string& name, const std::set<std::string>& allowed) {
  if (!section.IsMap()) fail(file, fmt::format("section '{}' must be a mapping", name));
  for (const auto& entry : section) {
    const auto key = entry.first.as<std::string>();
    if (!allowed.contains(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(file, fmt::format("unknown key '{}' in section '{}' (allowed: {})", key, name, list));
    }
  }
}

double positive_number(const std::filesystem::path& file, const YAML::Node& node,
                       const std::string& key) {
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    fail(file, fmt::format("'{}' must be a number", key));
  }
  if (!std::isfinite(value) || value <= 0.0)
    fail(file, fmt::format("'{}' must be > 0 (got {})", key, value));
  return value;
}

}  // namespace

PerceptionCellConfig load_perception_config(const std::filesystem::path& cell_file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(cell_file.string());
  } catch (const YAML::BadFile&) {
    fail(cell_file, "cannot be read");
  } catch (const YAML::Exception& e) {
    fail(cell_file, fmt::format("not valid YAML: {}", e.what()));
  }
  PerceptionCellConfig config;
  if (!root || root.IsNull()) return config;
  if (!root.IsMap()) fail(cell_file, "the top level must be a mapping");

  if (const YAML::Node source = root["source"];
      source && source.IsMap() && source["inner_diameter_mm"]) {
    config.inner_diameter_mm =
        positive_number(cell_file, source["inner_diameter_mm"], "source.inner_diameter_mm");
  }
  if (const YAML::Node camera = root["camera"]) {
    reject_unknown_keys(cell_file, camera, "camera",
                        {"centre_px", "container_centre_px", "radius_px", "mm_per_px", "device",
                         "width_px", "height_px", "exposure_ms", "white_balance_k", "calibration"});
    if (camera["centre_px"] && camera["container_centre_px"]) {
      fail(cell_file, "section 'camera' has both 'centre_px' and 'container_centre_px'");
    }
    const char* centre_key = camera["container_centre_px"] ? "container_centre_px" : "centre_px";
    for (const char* key : {centre_key, "mm_per_px"}) {
      if (!camera[key]) fail(cell_file, fmt::format("section 'camera' lacks '{}'", key));
    }
    const YAML::Node centre = camera[centre_key];
    if (!centre.IsSequence() || centre.size() != 2)
      fail(cell_file, fmt::format("'{}' must be [u, v]", centre_key));
    Calibration c;
    try {
      c.centre_px = {centre[0].as<double>(), centre[1].as<double>()};
    } catch (const YAML::Exception&) {
      fail(cell_file, fmt::format("'{}' must be two numbers [u, v]", centre_key));
    }
    if (!std::isfinite(c.centre_px.x) || !std::isfinite(c.centre_px.y)) {
      fail(cell_file, fmt::format("'{}' must be finite", centre_key));
    }
    c.mm_per_px = positive_number(cell_file, camera["mm_per_px"], "mm_per_px");
    c.radius_px = camera["radius_px"] ? positive_number(cell_file, camera["radius_px"], "radius_px")
                                      : config.inner_diameter_mm.value_or(65.0) / 2.0 / c.mm_per_px;
    c.source = CalibrationSource::given;
    config.camera = c;
    try {
      if (camera["device"]) config.device = camera["device"].as<std::string>();
      if (camera["width_px"]) config.v4l2.width_px = camera["width_px"].as<int>();
      if (camera["height_px"]) config.v4l2.height_px = camera["height_px"].as<int>();
      if (camera["white_balance_k"])
        config.v4l2.white_balance_k = camera["white_balance_k"].as<int>();
    } catch (const YAML::Exception&) {
      fail(cell_file, "camera device, width_px, height_px, white_balance_k: wrong type");
    }
    if (camera["exposure_ms"])
      config.v4l2.exposure_ms = positive_number(cell_file, camera["exposure_ms"], "exposure_ms");
    if (const YAML::Node k = camera["calibration"]) {
      reject_unknown_keys(cell_file, k, "camera.calibration",
                          {"mm_per_px", "rotation_deg", "camera_matrix", "distortion", "rms_px",
                           "images", "calibrated_utc"});
      LensCalibration lens;
      for (const char* key : {"mm_per_px", "rotation_deg", "camera_matrix", "distortion"})
        if (!k[key]) fail(cell_file, fmt::format("section 'camera.calibration' lacks '{}'", key));
      lens.mm_per_px = positive_number(cell_file, k["mm_per_px"], "calibration.mm_per_px");
      try {
        lens.rotation_deg = k["rotation_deg"].as<double>();
        const YAML::Node m = k["camera_matrix"], d = k["distortion"];
        if (!m.IsSequence() || m.size() != 4 || !d.IsSequence() || d.size() != 5)
          fail(cell_file, "camera.calibration: camera_matrix needs 4 numbers, distortion 5");
        for (std::size_t i = 0; i < 4; ++i) lens.camera_matrix[i] = m[i].as<double>();
        for (std::size_t i = 0; i < 5; ++i) lens.distortion[i] = d[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(cell_file, "camera.calibration: rotation_deg, camera_matrix, distortion: numbers");
      }
      try {
        lens.validate();
      } catch (const UsageError& e) {
        fail(cell_file, e.what());
      }
      config.lens = lens;
    }
  }
  if (const YAML::Node material = root["material"]) {
    reject_unknown_keys(cell_file, material, "material", {"density_mg_per_mm3", "name"});
    if (material["density_mg_per_mm3"]) {
      config.density_mg_per_mm3 =
          positive_number(cell_file, material["density_mg_per_mm3"], "density_mg_per_mm3");
    }
  }
  return config;
}

}  // namespace granular::perception
