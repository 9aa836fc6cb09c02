#pragma once
// k-means clustering of the material, weighted by mass.
#include <opencv2/core.hpp>

#include <vector>

#include "granular/perception/calibration.hpp"
#include "granular/perception/mass_map.hpp"

namespace granular::perception {

struct ClusteringOptions {
  /// Number of clusters; 0 chooses it: the number of connected patches holding at least
  /// `min_patch_mass_fraction` of the mass, clamped to [1, max_clusters].
  int clusters = 0;
  int max_clusters = 4;
  double min_patch_mass_fraction = 0.05;
  /// Samples drawn from the mass map (systematic resampling on cumulative mass, so each
  /// sample stands for the same mass: that is the mass weighting).
  int samples = 3000;
  int attempts = 3;
  /// Seed of cv::kmeans' initialisation (k-means++): the result is deterministic.
  unsigned long long seed = 12345;
};

struct Cluster {
  cv::Point2d centroid_mm;              ///< mass centroid of the cluster (container frame)
  double mass_mg = 0.0;                 ///< mass of the pixels nearest this centre
  std::vector<cv::Point2d> contour_mm;  ///< outer contour of its largest patch (simplified)
};

struct Clustering {
  std::vector<Cluster> clusters;  ///< sorted by mass, heaviest first
  cv::Point2d mass_centroid_mm;   ///< centroid of all material
  /// centroid of the heaviest cluster: the likeliest place with the most material
  [[nodiscard]] cv::Point2d main_centroid_mm() const {
    return clusters.empty() ? mass_centroid_mm : clusters.front().centroid_mm;
  }
};

/// Clusters the material pixels with cv::kmeans on mass-weighted samples of their
/// positions; each material pixel then joins its nearest centre, giving the clusters' mass,
/// mass centroid and contour (cv::findContours, cv::approxPolyDP to 1 px, in mm).
/// An empty mass map gives no clusters and a mass centroid at the origin.
/// Throws UsageError for options out of range (clusters < 0, max_clusters < 1, samples < 1).
Clustering cluster_material(const MassMap& mass_map, const Segmentation& segmentation,
                            const Calibration& calibration, const ClusteringOptions& options = {});

}  // namespace granular::perception
