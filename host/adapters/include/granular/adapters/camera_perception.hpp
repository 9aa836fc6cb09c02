#pragma once
// PerceptionPort over a perception::Camera and host/perception's analyse(): the same for the
// simulated camera, a folder of images and a V4L2 camera.
#include "granular/perception/analysis.hpp"
#include "granular/perception/camera.hpp"
#include "granular/perception/lens.hpp"

#include <optional>
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::adapters {
using supervisor::CellConfig;
using supervisor::PerceptionPort;
using supervisor::SceneAssessment;

class CameraPerception final : public PerceptionPort {
 public:
  /// Calibration from the cell file's camera section: with `camera.calibration` (from
  /// `granular camera calibrate`) every frame is undistorted and turned to the base axes
  /// first (perception::Rectifier); without, the camera is taken as aligned with the base
  /// axes, distortion-free, at the section's mm_per_px.
  CameraPerception(perception::Camera& camera, const CellConfig& cell);
  /// Captures and analyses; CellFault if the camera or the analysis fails.
  SceneAssessment assess(double source_mass_mg) override;
  /// One frame as perception analyses it (rectified when calibrated).
  [[nodiscard]] cv::Mat frame();
  /// The calibration of frame()'s image.
  [[nodiscard]] const perception::Calibration& calibration() const { return calibration_; }
  /// With the pile point: the candidate strokes are perception's gathering fan onto it
  /// (perception::plan_gathering) instead of the greedy strokes toward the wall point.
  SceneAssessment assess_toward(double source_mass_mg,
                                const std::optional<supervisor::PointMm>& pile_point) override;
  /// Each analysed frame, drawn with perception::draw_overlay (the strokes it returns) and
  /// PNG-encoded, goes to `sink`.
  void set_frame_sink(const supervisor::FrameSink& sink) override { sink_ = sink; }
  /// perception::scoop_inputs of `path` on the latest analysis's mass map.
  std::optional<supervisor::SeenInputs> seen_along(const supervisor::ScoopPath& path) override;

 private:
  perception::Analysis analyse(double source_mass_mg);
  /// The last analysed frame with `analysis`'s overlay to the sink (if any).
  void publish(const perception::Analysis& analysis);
  cv::Mat last_frame_;  // the frame of the last analysis, kept only while a sink is set
  supervisor::FrameSink sink_;
  perception::Camera& camera_;
  std::optional<perception::Rectifier> rectifier_;
  perception::Calibration calibration_;
  double density_mg_per_mm3_;
  std::optional<perception::MassMap> last_mass_map_;  ///< of the latest analysis
};

}  // namespace granular::adapters
