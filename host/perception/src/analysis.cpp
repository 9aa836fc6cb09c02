// The pipeline in one call, and its text / JSON reports.
#include "granular/perception/analysis.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "granular/perception/errors.hpp"

namespace granular::perception {

Analysis analyse(const cv::Mat& image_bgr, double mass_mg, double density_mg_per_mm3,
                 const Calibration& calibration, const AnalysisOptions& options) {
  if (image_bgr.empty()) throw PerceptionError("analysis: the image is empty");
  if (image_bgr.type() != CV_8UC3) throw PerceptionError("analysis: expected an 8-bit BGR image");
  Analysis a;
  a.calibration = calibration;
  a.mass_mg = mass_mg;
  a.density_mg_per_mm3 = density_mg_per_mm3;
  a.segmentation = segment_material(image_bgr, calibration, options.segmentation);
  a.mass_map =
      build_mass_map(a.segmentation, calibration, mass_mg, density_mg_per_mm3, options.mass_map);
  a.covered_fraction = a.segmentation.covered_fraction();
  a.covered_area_mm2 = a.mass_map.covered_area_mm2;
  a.uniform_height_mm = a.mass_map.uniform_height_mm;
  a.score = distribution_score(a.mass_map, calibration, density_mg_per_mm3, options.score);
  a.clustering = cluster_material(a.mass_map, a.segmentation, calibration, options.clustering);
  a.main_centroid_mm = a.clustering.main_centroid_mm();
  a.paths = plan_paths(a.mass_map, a.clustering, calibration, options.paths);
  return a;
}

namespace {

nlohmann::json point(cv::Point2d p) {
  return nlohmann::json::array({p.x, p.y});
}

std::string pt(cv::Point2d p) {
  return fmt::format("({:.2f}, {:.2f})", p.x, p.y);
}

}  // namespace

std::string format_text(const Analysis& a) {
  std::string s;
  const auto& c = a.calibration;
  s += fmt::format(
      "calibration ({}): centre ({:.1f}, {:.1f}) px, radius {:.1f} px, {:.4f} mm/px (floor radius "
      "{:.2f} mm)\n",
      to_string(c.source), c.centre_px.x, c.centre_px.y, c.radius_px, c.mm_per_px, c.radius_mm());
  s += fmt::format("mass {:.1f} mg, density {:.3f} mg/mm^3, mass model {}\n", a.mass_mg,
                   a.density_mg_per_mm3, to_string(a.mass_map.model));
  s += fmt::format("covered fraction {:.3f} ({:.0f} mm^2), uniform height {:.3f} mm\n",
                   a.covered_fraction, a.covered_area_mm2, a.uniform_height_mm);
  s += fmt::format("distribution score {:.2f} (peak footprint height {:.3f} mm at {} mm)\n",
                   a.score.score, a.score.peak_height_mm, pt(a.score.peak_mm));
  s += fmt::format("mass centroid {} mm, main centroid {} mm\n", pt(a.clustering.mass_centroid_mm),
                   pt(a.main_centroid_mm));
  for (size_t i = 0; i < a.clustering.clusters.size(); ++i) {
    const auto& k = a.clustering.clusters[i];
    s += fmt::format("cluster {}: centroid {} mm, {:.1f} mg, contour {} points\n", i + 1,
                     pt(k.centroid_mm), k.mass_mg, k.contour_mm.size());
  }
  s += fmt::format("usable floor radius {:.2f} mm, wall point {} mm\n", a.paths.usable_radius_mm,
                   pt(a.paths.wall_point_mm));
  s += fmt::format("scooping path {} -> {} mm ({:.1f} mm)\n", pt(a.paths.scoop.from_mm),
                   pt(a.paths.scoop.to_mm), a.paths.scoop.length_mm());
  for (size_t i = 0; i < a.paths.strokes.size(); ++i) {
    const auto& k = a.paths.strokes[i];
    s += fmt::format("stroke {}: {} -> {} mm ({:.1f} mm), gathers {:.1f} mg\n", i + 1,
                     pt(k.path.from_mm), pt(k.path.to_mm), k.path.length_mm(), k.gathered_mg);
  }
  return s;
}

std::string format_json(const Analysis& a) {
  nlohmann::json j;
  j["calibration"] = {{"source", to_string(a.calibration.source)},
                      {"centre_px", point(a.calibration.centre_px)},
                      {"radius_px", a.calibration.radius_px},
                      {"mm_per_px", a.calibration.mm_per_px},
                      {"radius_mm", a.calibration.radius_mm()}};
  j["mass_mg"] = a.mass_mg;
  j["density_mg_per_mm3"] = a.density_mg_per_mm3;
  j["mass_model"] = to_string(a.mass_map.model);
  j["covered_fraction"] = a.covered_fraction;
  j["covered_area_mm2"] = a.covered_area_mm2;
  j["uniform_height_mm"] = a.uniform_height_mm;
  j["score"] = a.score.score;
  j["score_peak_height_mm"] = a.score.peak_height_mm;
  j["score_peak_mm"] = point(a.score.peak_mm);
  j["mass_centroid_mm"] = point(a.clustering.mass_centroid_mm);
  j["main_centroid_mm"] = point(a.main_centroid_mm);
  j["clusters"] = nlohmann::json::array();
  for (const auto& k : a.clustering.clusters) {
    nlohmann::json contour = nlohmann::json::array();
    for (const auto& p : k.contour_mm) contour.push_back(point(p));
    j["clusters"].push_back(
        {{"centroid_mm", point(k.centroid_mm)}, {"mass_mg", k.mass_mg}, {"contour_mm", contour}});
  }
  j["usable_radius_mm"] = a.paths.usable_radius_mm;
  j["wall_point_mm"] = point(a.paths.wall_point_mm);
  j["scoop_path_mm"] = {point(a.paths.scoop.from_mm), point(a.paths.scoop.to_mm)};
  j["strokes"] = nlohmann::json::array();
  for (const auto& k : a.paths.strokes) {
    j["strokes"].push_back({{"from_mm", point(k.path.from_mm)},
                            {"to_mm", point(k.path.to_mm)},
                            {"gathered_mg", k.gathered_mg}});
  }
  return j.dump(2);
}

}  // namespace granular::perception
