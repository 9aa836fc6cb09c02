#pragma once
// The floor geometry of pile building and scooping, in the source container's frame (mm, the
// container's centre at the origin): the pile point strokes gather toward and scoops end at,
// the radial path a slanted scoop falls back to, golden-angle turns of a scoop path about
// the centre, and "the same band" (two paths whose ends lie within given distances).
// Pure functions: no cell, no state.
#include <functional>
#include <optional>

#include "granular/supervisor/ports.hpp"

namespace granular::supervisor {

/// The golden angle, 360 * (1 - 1/phi) = 137.5077... deg, as the method has always turned
/// scoop paths by it: rounded to 137.508 (kept at that value so that the dispenses at a seed
/// do not change). Successive turns by it spread paths evenly around the floor.
inline constexpr double golden_angle_deg = 137.508;

/// The turn of the `k`-th golden-angle step: k x golden_angle_deg (not reduced mod 360).
[[nodiscard]] double golden_turn_deg(int k);

/// True if `point` is at the container's centre (within 1e-6 mm): no radial direction.
[[nodiscard]] bool at_centre(const PointMm& point);

/// Distance between two floor points, mm.
[[nodiscard]] double distance_mm(const PointMm& a, const PointMm& b);

/// `path` turned counter-clockwise by `angle_deg` about the container's centre.
[[nodiscard]] ScoopPath rotated_about_centre(const ScoopPath& path, double angle_deg);

/// `path` turned by the `k`-th golden-angle step about the centre.
[[nodiscard]] ScoopPath golden_turn(const ScoopPath& path, int k);

/// The same end reached straight in from the centre's side (radial, the scoop's body clear
/// of the wall), as long as `path` and at least `min_length_mm`: what a path that meets the
/// wall at a slant falls back to. `path` itself if its end is at the centre.
[[nodiscard]] ScoopPath radial_path(const ScoopPath& path, double min_length_mm);

/// True if the ends are within `start_within_mm` and `end_within_mm` of each other:
/// `a_start` of `b_start` and `a_end` of `b_end` (strictly less).
[[nodiscard]] bool ends_within(const PointMm& a_start, const PointMm& a_end, const PointMm& b_start,
                               const PointMm& b_end, double start_within_mm, double end_within_mm);
/// Two strokes along the same band: start and end each within `within_mm`.
[[nodiscard]] bool same_band(const Stroke& a, const Stroke& b, double within_mm);
/// Two scoop paths through the same band: starts within `start_within_mm`, ends within
/// `end_within_mm`.
[[nodiscard]] bool same_band(const ScoopPath& a, const ScoopPath& b, double start_within_mm,
                             double end_within_mm);

/// A stroke from `from` toward `pile_point` that stops `short_mm` before it (the blade drops
/// what it pushed just ahead of where it stops); it ends at `from` (zero length) if `from`
/// is within `short_mm` of the point.
[[nodiscard]] Stroke stroke_toward(const PointMm& from, const PointMm& pile_point, double short_mm);

/// `path` made to end at `pile_point`; if it is then shorter than `min_length_mm`, it starts
/// `min_length_mm` radially inward of the point instead.
[[nodiscard]] ScoopPath scoop_path_to(const ScoopPath& path, const PointMm& pile_point,
                                      double min_length_mm);

/// The approach of a scoop at a pile: `path` with its start moved back along it (away from
/// its end) by 0, step_mm, 2 step_mm, ... up to max_back_mm, keeping the start within the
/// floor circle through the end (centred on the container). `swept_mg_of` gives a
/// candidate's band mass (nullopt: no more candidates). Returns the shortest candidate whose
/// band holds at least (1 - slack_fraction) of the most any candidate's does: the blade runs
/// under the whole pile, with as little empty floor before it as that allows.
[[nodiscard]] ScoopPath pile_approach(
    const ScoopPath& path,
    const std::function<std::optional<double>(const ScoopPath&)>& swept_mg_of, double max_back_mm,
    double step_mm, double slack_fraction);
}  // namespace granular::supervisor
