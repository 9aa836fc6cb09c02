#include "granular/adapters/camera_perception.hpp"

#include "granular/common/errors.hpp"

namespace granular::adapters {

CameraPerception::CameraPerception(perception::Camera& camera, const CellConfig& cell)
    : camera_(camera), density_mg_per_mm3_(cell.material.density_mg_per_mm3) {
  calibration_.centre_px = {cell.camera.container_centre_px[0], cell.camera.container_centre_px[1]};
  calibration_.mm_per_px = cell.camera.mm_per_px;
  calibration_.radius_px = 0.5 * cell.source.inner_diameter_mm / cell.camera.mm_per_px;
}

perception::Analysis CameraPerception::analyse(double source_mass_mg) {
  try {
    perception::AnalysisOptions options;
    options.mass_map.model = perception::MassModel::intensity_thickness;
    const double mass_mg = std::max(0.0, source_mass_mg);
    perception::Analysis a =
        perception::analyse(camera_.capture(), mass_mg, density_mg_per_mm3_, calibration_, options);
    return a;
  } catch (const std::exception& e) {
    throw CellFault(std::string("perception: ") + e.what());
  }
}

SceneAssessment CameraPerception::assess_toward(
    double source_mass_mg, const std::optional<supervisor::PointMm>& pile_point) {
  perception::Analysis a = analyse(source_mass_mg);
  SceneAssessment s;
  s.score = a.score.score;
  s.covered_fraction = a.covered_fraction;
  s.scoop_path = {{a.paths.scoop.from_mm.x, a.paths.scoop.from_mm.y},
                  {a.paths.scoop.to_mm.x, a.paths.scoop.to_mm.y}};
  const cv::Point2d pile =
      pile_point ? cv::Point2d(pile_point->x_mm, pile_point->y_mm) : a.paths.wall_point_mm;
  try {
    for (const auto& st : perception::plan_gathering(a.mass_map, calibration_, pile))
      s.strokes.push_back(
          {{st.path.from_mm.x, st.path.from_mm.y}, {st.path.to_mm.x, st.path.to_mm.y}});
  } catch (const std::exception& e) {
    throw CellFault(std::string("perception: ") + e.what());
  }
  return s;
}

SceneAssessment CameraPerception::assess(double source_mass_mg) {
  const perception::Analysis a = analyse(source_mass_mg);
  SceneAssessment s;
  s.score = a.score.score;
  s.covered_fraction = a.covered_fraction;
  s.scoop_path = {{a.paths.scoop.from_mm.x, a.paths.scoop.from_mm.y},
                  {a.paths.scoop.to_mm.x, a.paths.scoop.to_mm.y}};
  for (const auto& st : a.paths.strokes)
    if (st.path.length_mm() >= 2.0)
      s.strokes.push_back(
          {{st.path.from_mm.x, st.path.from_mm.y}, {st.path.to_mm.x, st.path.to_mm.y}});
  return s;
}

}  // namespace granular::adapters
