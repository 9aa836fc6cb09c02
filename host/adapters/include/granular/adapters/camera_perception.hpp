#pragma once
// PerceptionPort over a perception::Camera and host/perception's analyse(): the same for the
// simulated camera, a folder of images and a V4L2 camera.
#include "granular/perception/analysis.hpp"
#include "granular/perception/camera.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::adapters {
using supervisor::CellConfig;
using supervisor::PerceptionPort;
using supervisor::SceneAssessment;

class CameraPerception final : public PerceptionPort {
 public:
  /// Calibration from the cell file's camera section.
  CameraPerception(perception::Camera& camera, const CellConfig& cell);
  /// Captures and analyses; CellFault if the camera or the analysis fails.
  SceneAssessment assess(double source_mass_mg) override;
  /// With the pile point: the candidate strokes are perception's gathering fan onto it
  /// (perception::plan_gathering) instead of the greedy strokes toward the wall point.
  SceneAssessment assess_toward(double source_mass_mg,
                                const std::optional<supervisor::PointMm>& pile_point) override;

 private:
  perception::Analysis analyse(double source_mass_mg);
  perception::Camera& camera_;
  perception::Calibration calibration_;
  double density_mg_per_mm3_;
};

}  // namespace granular::adapters
