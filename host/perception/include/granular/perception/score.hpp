#pragma once
// The material distribution score (what the scoop GPR learns scooped mass from).
#include <opencv2/core.hpp>

#include "granular/perception/calibration.hpp"
#include "granular/perception/mass_map.hpp"

namespace granular::perception {

struct ScoreOptions {
  /// Diameter of the footprint window (mm): the scoop's width (18 mm blade).
  double footprint_diameter_mm = 18.0;
  /// Reference height (mm): a footprint holding a scoop's capacity (about 800 mg of sand
  /// over the 30 x 18 mm scoop floor at 1.5 mg/mm^3) is about 1 mm deep.
  double reference_height_mm = 1.0;
};

struct DistributionScore {
  double score = 0.0;           ///< in [0, 10)
  double peak_height_mm = 0.0;  ///< the best footprint's mean material height
  cv::Point2d peak_mm;          ///< where that footprint is centred (container frame)
};

/// score = 10 * (1 - exp(-H / H_ref)), where H is the largest mean material height found in
/// a disk of footprint_diameter_mm anywhere on the floor (mass map divided by density and
/// pixel area, box-averaged over the disk). Range [0, 10): 0 for an empty container, it
/// rises as material gathers into a scoop-sized place (for a fixed mass, a smaller patch
/// means a thicker one) and as the mass grows; it saturates once a footprint holds several
/// scoops' worth. Sand at the default H_ref: 1000 mg spread evenly over the 65 mm floor
/// scores 1.8, 3000 mg evenly 4.5, 1000 mg in one 18 mm pile 9.3.
/// A function of the image (through the mass map's shape) and the scale's mass alone.
/// Preconditions: density_mg_per_mm3 > 0; options positive (UsageError otherwise).
DistributionScore distribution_score(const MassMap& mass_map, const Calibration& calibration,
                                     double density_mg_per_mm3, const ScoreOptions& options = {});

}  // namespace granular::perception
