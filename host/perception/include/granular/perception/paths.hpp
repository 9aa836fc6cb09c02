#pragma once
// Tool paths in the container frame (mm): the scooping path and the pile-building strokes.
#include <opencv2/core.hpp>

#include <vector>

#include "granular/perception/calibration.hpp"
#include "granular/perception/clustering.hpp"
#include "granular/perception/mass_map.hpp"

namespace granular::perception {

struct PathOptions {
  double scoop_width_mm = 18.0;
  /// Clearance kept from the wall on top of half the scoop's width.
  double wall_margin_mm = 3.0;
  /// Pile-building strokes start within this of the wall (the blade, tangential there,
  /// reaches the material by the wall; the scooping path keeps wall_margin + width / 2).
  double stroke_wall_margin_mm = 4.0;
  /// The scooping path is at least this long (its start moves inward if the centroid is
  /// already at the wall).
  double min_scoop_length_mm = 10.0;
  /// Strokes shorter than this are not planned.
  double min_stroke_length_mm = 5.0;
  int max_strokes = 8;
  /// Stop adding strokes once the next would gather less than this fraction of the mass.
  double min_gain_fraction = 0.03;
  /// Contour points tried as stroke starts (evenly spaced along all contours).
  int max_candidates = 64;
  /// Gathering strokes (plan_gathering): neighbouring strokes' starts on the rim are at most
  /// this share of the scoop's width apart less an overlap: their bands overlap by this share.
  double gather_overlap = 0.25;
};

struct Segment {
  cv::Point2d from_mm;
  cv::Point2d to_mm;
  [[nodiscard]] double length_mm() const;
};

struct Stroke {
  Segment path;
  /// Mass not yet gathered by earlier strokes that this stroke's swept band (scoop width)
  /// covers, from the mass map.
  double gathered_mg = 0.0;
};

struct Paths {
  /// Usable floor radius: floor radius - wall_margin - scoop_width / 2. Every path point
  /// is at most this far from the centre.
  double usable_radius_mm = 0.0;
  /// Strokes start at most this far from the centre (radius - stroke_wall_margin_mm, at
  /// least usable_radius_mm).
  double stroke_start_radius_mm = 0.0;
  cv::Point2d wall_point_mm;    ///< the usable-floor point nearest the main centroid
  Segment scoop;                ///< from the main centroid (clamped) to the wall point
  std::vector<Stroke> strokes;  ///< in execution order: most mass first
  double strokes_gathered_mg = 0.0;
};

/// Plans the paths. The wall point W is where the ray from the container centre through
/// the main centroid meets the usable floor circle (if the centroid is within 1 mm of the
/// centre the ray points along +x). The scooping path runs from the main centroid (moved
/// inward along the ray if closer to W than min_scoop_length_mm) to W. Pile-building
/// strokes start at contour points of the clusters (projected into the disk stroke_wall_margin_mm
/// inside the wall) and end at W; they are chosen greedily, each the candidate whose swept band
/// (scoop width about the segment) covers the most mass not yet covered, until max_strokes or the
/// gain falls below min_gain_fraction of the mass: the most mass with the fewest strokes. The
/// usable disk is convex, so no path leaves it. Throws UsageError if the options are not positive
/// or leave no usable floor.
Paths plan_paths(const MassMap& mass_map, const Clustering& clustering,
                 const Calibration& calibration, const PathOptions& options = {});

/// Pile-building strokes that gather the material onto one pile point P (container frame,
/// mm): a fan of strokes that all end at P and start on the circle stroke_start_radius_mm
/// (as plan_paths), their starts spaced along that circle so that neighbouring bands (the
/// scoop's width) overlap by gather_overlap. In execution order: the start farthest from P
/// first (the far side), then alternately either side of it, inward toward P; each stroke
/// gathers what lies in its band that no earlier stroke's band covered (mass map), so a
/// later stroke sweeps toward the pile and never across it. Strokes whose band holds less
/// than min_gain_fraction of the mass, or shorter than min_stroke_length_mm, are left out;
/// at most max_strokes. Throws UsageError as plan_paths.
std::vector<Stroke> plan_gathering(const MassMap& mass_map, const Calibration& calibration,
                                   cv::Point2d pile_point_mm, const PathOptions& options = {});

}  // namespace granular::perception
