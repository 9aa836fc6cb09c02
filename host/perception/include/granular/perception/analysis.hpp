#pragma once
// The whole perception pipeline of the paper's section 5 in one call.
#include <opencv2/core.hpp>

#include <string>

#include "granular/perception/calibration.hpp"
#include "granular/perception/clustering.hpp"
#include "granular/perception/mass_map.hpp"
#include "granular/perception/paths.hpp"
#include "granular/perception/score.hpp"
#include "granular/perception/segmentation.hpp"

namespace granular::perception {

struct AnalysisOptions {
  SegmentationOptions segmentation;
  MassMapOptions mass_map;
  ScoreOptions score;
  ClusteringOptions clustering;
  PathOptions paths;
};

struct Analysis {
  Calibration calibration;  ///< the one used (given or detected)
  double mass_mg = 0.0;
  double density_mg_per_mm3 = 0.0;
  double covered_fraction = 0.0;  ///< material pixels / analysed floor pixels, [0, 1]
  double covered_area_mm2 = 0.0;
  double uniform_height_mm = 0.0;
  DistributionScore score;
  Clustering clustering;
  cv::Point2d main_centroid_mm;
  Paths paths;
  Segmentation segmentation;  ///< masks, for overlays and callers that want them
  MassMap mass_map;
};

/// Runs segmentation, mass map, score, clustering and path planning on one image.
/// Preconditions: CV_8UC3 BGR image (the camera convention); mass_mg >= 0; density > 0.
/// Throws PerceptionError for an empty/ill-typed image, UsageError for bad numbers.
Analysis analyse(const cv::Mat& image_bgr, double mass_mg, double density_mg_per_mm3,
                 const Calibration& calibration, const AnalysisOptions& options = {});

/// Human-readable multi-line report (calibration, covered fraction, score, centroid,
/// clusters, scooping path, strokes).
std::string format_text(const Analysis& analysis);
/// The same as one JSON object (keys documented in host/perception/README.md).
std::string format_json(const Analysis& analysis);

/// Draws the floor circle, the material outline, the clusters' contours and centroids, the
/// scooping path (green) and the numbered strokes (red) on a copy of the image.
cv::Mat draw_overlay(const cv::Mat& image_bgr, const Analysis& analysis);

}  // namespace granular::perception
