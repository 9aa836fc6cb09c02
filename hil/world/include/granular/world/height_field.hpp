#pragma once
// The material in the source container as a height field over its circular floor.
//
// Each square cell (default 0.5 mm) holds an integer number of mass quanta (1 quantum =
// 1e-10 mg), so moving material between cells, the scoop and the other containers
// conserves mass exactly. Height = mass / (bulk density * cell area). Coordinates are in
// the container frame (origin at the centre of the floor, mm). A cell belongs to the
// container when its centre lies within the inner radius; the wall holds material (no
// flow across it).
#include <cstdint>
#include <optional>
#include <vector>

namespace granular::world {

/// One mass quantum in mg. All masses inside the world are integer multiples of it.
inline constexpr double kMassQuantumMg = 1e-10;
using MassQuanta = std::int64_t;
/// Mass in mg to quanta (rounded to the nearest). Precondition: mass_mg >= 0, finite.
MassQuanta to_quanta(double mass_mg);
inline double to_mg(MassQuanta q) {
  return static_cast<double>(q) * kMassQuantumMg;
}

class HeightField {
 public:
  /// Throws std::invalid_argument unless radius_mm > 0, 0 < cell_mm <= radius_mm,
  /// density > 0 and 0 < repose_angle_deg < 90.
  HeightField(double radius_mm, double cell_mm, double density_mg_per_mm3, double repose_angle_deg);

  [[nodiscard]] int cells_per_side() const { return n_; }
  [[nodiscard]] double cell_mm() const { return cell_mm_; }
  [[nodiscard]] double radius_mm() const { return radius_mm_; }
  [[nodiscard]] double repose_angle_deg() const { return repose_deg_; }
  [[nodiscard]] int index(int ix, int iy) const { return iy * n_ + ix; }
  [[nodiscard]] bool in_grid(int ix, int iy) const {
    return ix >= 0 && iy >= 0 && ix < n_ && iy < n_;
  }
  /// True when the cell's centre is inside the container. Precondition: in_grid.
  [[nodiscard]] bool inside(int ix, int iy) const {
    return inside_[static_cast<std::size_t>(index(ix, iy))] != 0;
  }
  [[nodiscard]] double cell_x_mm(int ix) const { return (ix + 0.5) * cell_mm_ - half_extent_mm_; }
  [[nodiscard]] double cell_y_mm(int iy) const { return (iy + 0.5) * cell_mm_ - half_extent_mm_; }
  /// Grid column/row containing a coordinate (may be outside the grid).
  [[nodiscard]] int column_of(double x_mm) const;
  [[nodiscard]] int row_of(double y_mm) const;
  /// The inside cell containing (x, y), if any.
  [[nodiscard]] std::optional<int> cell_at(double x_mm, double y_mm) const;

  [[nodiscard]] MassQuanta quanta(int idx) const { return q_[static_cast<std::size_t>(idx)]; }
  [[nodiscard]] double height_mm(int idx) const {
    return static_cast<double>(quanta(idx)) * mm_per_quantum_;
  }
  /// Height at a point (0 outside the container).
  [[nodiscard]] double height_at_mm(double x_mm, double y_mm) const;
  /// Quanta that make a cell `h_mm` high.
  [[nodiscard]] MassQuanta quanta_for_height(double h_mm) const;
  [[nodiscard]] double mm_per_quantum() const { return mm_per_quantum_; }

  /// Adds q >= 0 quanta to an inside cell and marks it for relaxation.
  void add(int idx, MassQuanta q);
  /// Removes up to q quanta from a cell; returns what was removed. Marks it for relaxation.
  MassQuanta remove(int idx, MassQuanta q);

  [[nodiscard]] MassQuanta total_quanta() const { return total_; }
  [[nodiscard]] double total_mass_mg() const { return to_mg(total_); }
  /// Highest material surface in the container (cached; O(cells) after a change).
  [[nodiscard]] double max_height_mm() const;
  /// An upper bound of max_height_mm() in O(1): raised by add(), never lowered by
  /// remove() or relax() until max_height_mm() is called.
  [[nodiscard]] double max_height_bound_mm() const {
    return static_cast<double>(max_bound_q_) * mm_per_quantum_;
  }

  /// Sandpile relaxation: wherever the height difference between two neighbouring cells
  /// (8-neighbourhood, distance cell or cell*sqrt(2)) exceeds tan(repose) * distance,
  /// material moves downhill until no slope exceeds it by more than slope_tolerance().
  /// Only cells marked by add()/remove() (and the avalanches they start) are visited.
  /// Returns the number of cell visits. Mass is conserved exactly.
  std::size_t relax();
  [[nodiscard]] bool needs_relaxation() const { return !work_.empty(); }
  /// Largest slope (height difference / distance) between two inside neighbours.
  [[nodiscard]] double max_neighbour_slope() const;
  /// Slope excess relax() may leave (height difference / distance), a few 1e-6.
  [[nodiscard]] double slope_tolerance() const;
  /// Marks every inside cell for relaxation (after an initial state was written).
  void mark_all();

 private:
  void mark(int idx) {
    auto& f = queued_[static_cast<std::size_t>(idx)];
    if (f == 0) {
      f = 1;
      work_.push_back(idx);
    }
  }
  void mark_with_neighbours(int idx);
  int n_;
  double radius_mm_, cell_mm_, half_extent_mm_, repose_deg_;
  double mm_per_quantum_;
  MassQuanta max_diff_orth_, max_diff_diag_, tolerance_q_;
  std::vector<MassQuanta> q_;
  std::vector<std::uint8_t> inside_;
  std::vector<std::uint8_t> queued_;
  std::vector<std::uint8_t> neighbours_;  // bit k: neighbour k (relax()'s order) exists
  std::vector<int> work_, current_;
  MassQuanta total_ = 0;
  mutable bool max_dirty_ = true;
  mutable double max_height_cache_ = 0.0;
  mutable MassQuanta max_bound_q_ = 0;
};

}  // namespace granular::world
