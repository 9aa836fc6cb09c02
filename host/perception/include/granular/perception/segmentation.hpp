#pragma once
// Segmentation of material against the container floor.
#include <opencv2/core.hpp>

#include "granular/perception/calibration.hpp"

namespace granular::perception {

struct SegmentationOptions {
  /// The empty floor's colour under the reference light (BGR). Only its chromaticity is
  /// used, so it does not depend on the light level. Default: the simulated cell's floor.
  cv::Vec3d floor_bgr{45.0, 40.0, 38.0};
  /// Ring just inside the rim left out of the analysis (mm): the wall's edge, glare.
  double rim_exclusion_mm = 0.8;
  /// Chromaticity distance from the floor that marks material, at least this, and at least
  /// `noise_sigmas` times the measured noise of floor chromaticity.
  double min_chroma_distance = 0.035;
  /// Brightness over the fitted floor brightness that marks material, at least this ratio,
  /// and at least `noise_sigmas` times the measured noise of floor brightness above 1.
  double min_brightness_ratio = 1.35;
  double noise_sigmas = 5.0;
  /// Connected specks smaller than this (mm^2) are dropped; holes smaller are filled.
  double min_blob_area_mm2 = 1.0;
};

struct Segmentation {
  cv::Mat floor_mask;     ///< CV_8U, 255 on the analysed floor (disk minus rim exclusion)
  cv::Mat material_mask;  ///< CV_8U, 255 where material was found (a subset of floor_mask)
  /// Per-pixel coverage estimate in [0, 1] (CV_32F, 0 off the floor): how far the pixel's
  /// illumination-flattened colour lies from the floor towards the material's colour.
  /// Used by the intensity-to-thickness mass model.
  cv::Mat coverage;
  int floor_pixels = 0;     ///< analysed floor pixels (floor_mask)
  int material_pixels = 0;  ///< material pixels found (material_mask)
  /// Pixels of the whole floor disk (radius_px), including the excluded ring at the rim.
  double full_floor_pixels = 0.0;
  /// Material pixels estimated on the whole floor: those found, plus the excluded ring's
  /// pixels times the covered fraction of an equally wide band just inside it.
  double estimated_covered_pixels = 0.0;
  /// Covered fraction of the whole floor, in [0, 1].
  [[nodiscard]] double covered_fraction() const {
    return full_floor_pixels > 0.0 ? estimated_covered_pixels / full_floor_pixels : 0.0;
  }
};

/// Segments material on the container floor. Two cues, either marks material:
///  - chromaticity (B, G, R each divided by their sum) differs from the floor's: invariant
///    to the light level, so a lighting gradient and a shadow change nothing;
///  - brightness over a smooth floor-brightness surface (a quadratic in u, v fitted by
///    iterated least squares to the pixels the first cue calls floor, or to the darker
///    pixels if the material is as grey as the floor) is above a threshold: catches
///    materials with the floor's hue. Each threshold is chosen per image from the measured
///    floor noise (see SegmentationOptions).
/// The image is smoothed first (3x3 Gaussian) against pixel noise; the result is opened
/// and closed (3x3) and specks and holes below min_blob_area_mm2 are removed. Glare on the
/// rim never matters: everything outside the floor disk minus rim_exclusion_mm is masked.
/// Preconditions: CV_8UC3 BGR image; calibration valid and the floor disk mostly inside
/// the image. Throws PerceptionError if the image is empty or not CV_8UC3, or if fewer
/// than 1000 floor pixels lie inside the image. Cost: a few ms at 640x480.
Segmentation segment_material(const cv::Mat& image_bgr, const Calibration& calibration,
                              const SegmentationOptions& options = {});

}  // namespace granular::perception
