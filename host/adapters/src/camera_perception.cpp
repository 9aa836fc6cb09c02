#include "granular/adapters/camera_perception.hpp"

#include <opencv2/imgcodecs.hpp>

#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"
#include "granular/perception/scoop_inputs.hpp"

namespace granular::adapters {

namespace {

std::optional<perception::Rectifier> rectifier_for(const CellConfig& cell) {
  const auto& k = cell.camera.calibration;
  if (!k) return std::nullopt;
  perception::LensCalibration lens;
  lens.mm_per_px = k->mm_per_px;
  lens.rotation_deg = k->rotation_deg;
  lens.camera_matrix = k->camera_matrix;
  lens.distortion = k->distortion;
  return perception::Rectifier(
      lens, {cell.camera.container_centre_px[0], cell.camera.container_centre_px[1]},
      cell.source.inner_diameter_mm);
}

}  // namespace

CameraPerception::CameraPerception(perception::Camera& camera, const CellConfig& cell)
    : camera_(camera),
      rectifier_(rectifier_for(cell)),
      density_mg_per_mm3_(cell.material.density_mg_per_mm3) {
  if (rectifier_) {
    calibration_ = rectifier_->calibration();
  } else {
    calibration_.centre_px = {cell.camera.container_centre_px[0],
                              cell.camera.container_centre_px[1]};
    calibration_.mm_per_px = cell.camera.mm_per_px;
    calibration_.radius_px = 0.5 * cell.source.inner_diameter_mm / cell.camera.mm_per_px;
  }
}

cv::Mat CameraPerception::frame() {
  cv::Mat raw = camera_.capture();
  return rectifier_ ? rectifier_->rectify(raw) : raw;
}

perception::Analysis CameraPerception::analyse(double source_mass_mg) {
  try {
    perception::AnalysisOptions options;
    options.mass_map.model = perception::MassModel::intensity_thickness;
    cv::Mat image = frame();
    if (sink_) last_frame_ = image;
    perception::Analysis a = perception::analyse(image, std::max(0.0, source_mass_mg),
                                                 density_mg_per_mm3_, calibration_, options);
    last_mass_map_ = a.mass_map;
    return a;
  } catch (const Aborted&) {
    throw;  // a stop request, not a fault of the camera
  } catch (const std::exception& e) {
    throw CellFault(std::string("perception: ") + e.what());
  }
}

void CameraPerception::publish(const perception::Analysis& analysis) {
  if (!sink_ || last_frame_.empty()) return;
  supervisor::PerceivedFrame f;
  const cv::Mat drawn = perception::draw_overlay(last_frame_, analysis);
  if (!cv::imencode(".png", drawn, f.png)) return;  // an operator's view, never the dose's
  f.width_px = drawn.cols;
  f.height_px = drawn.rows;
  f.score = analysis.score.score;
  f.covered_fraction = analysis.covered_fraction;
  last_frame_.release();
  sink_(f);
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
    a.paths.strokes = perception::plan_gathering(a.mass_map, calibration_, pile);
  } catch (const std::exception& e) {
    throw CellFault(std::string("perception: ") + e.what());
  }
  for (const auto& st : a.paths.strokes)
    s.strokes.push_back(
        {{st.path.from_mm.x, st.path.from_mm.y}, {st.path.to_mm.x, st.path.to_mm.y}});
  publish(a);
  return s;
}

std::optional<supervisor::SeenInputs> CameraPerception::seen_along(
    const supervisor::ScoopPath& path) {
  if (!last_mass_map_) return std::nullopt;
  const perception::ScoopInputs in =
      perception::scoop_inputs(*last_mass_map_, calibration_, {path.start.x_mm, path.start.y_mm},
                               {path.end.x_mm, path.end.y_mm}, density_mg_per_mm3_);
  return supervisor::SeenInputs{in.swept_mg, in.lip_height_mm, in.path_in_material_mm};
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
  publish(a);
  return s;
}

}  // namespace granular::adapters
