#include "granular/world/height_field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granular/common/angles.hpp"

namespace granular::world {

MassQuanta to_quanta(double mass_mg) {
  if (!std::isfinite(mass_mg) || mass_mg < 0.0)
    throw std::invalid_argument("mass must be finite and >= 0 mg");
  return static_cast<MassQuanta>(std::llround(mass_mg / kMassQuantumMg));
}

HeightField::HeightField(double radius_mm, double cell_mm, double density_mg_per_mm3,
                         double repose_angle_deg)
    : radius_mm_(radius_mm), cell_mm_(cell_mm), repose_deg_(repose_angle_deg) {
  if (!(radius_mm > 0.0) || !(cell_mm > 0.0) || cell_mm > radius_mm)
    throw std::invalid_argument("HeightField: need radius_mm > 0 and 0 < cell_mm <= radius_mm");
  if (!(density_mg_per_mm3 > 0.0)) throw std::invalid_argument("HeightField: density must be > 0");
  if (!(repose_angle_deg > 0.0 && repose_angle_deg < 90.0))
    throw std::invalid_argument("HeightField: repose angle must be in (0, 90) deg");
  n_ = static_cast<int>(std::ceil(2.0 * radius_mm / cell_mm));
  half_extent_mm_ = 0.5 * n_ * cell_mm;
  mm_per_quantum_ = kMassQuantumMg / (density_mg_per_mm3 * cell_mm * cell_mm);
  const double tan_r = std::tan(deg_to_rad_stepwise(repose_angle_deg));
  max_diff_orth_ = static_cast<MassQuanta>(tan_r * cell_mm / mm_per_quantum_);
  max_diff_diag_ = static_cast<MassQuanta>(tan_r * cell_mm * std::numbers::sqrt2 / mm_per_quantum_);
  tolerance_q_ = std::max<MassQuanta>(16, static_cast<MassQuanta>(1e-6 / mm_per_quantum_));
  const auto cells = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  q_.assign(cells, 0);
  inside_.assign(cells, 0);
  queued_.assign(cells, 0);
  for (int iy = 0; iy < n_; ++iy)
    for (int ix = 0; ix < n_; ++ix)
      inside_[static_cast<std::size_t>(index(ix, iy))] =
          std::hypot(cell_x_mm(ix), cell_y_mm(iy)) <= radius_mm ? 1 : 0;
  // Which of the 8 neighbours (the order relax() uses) exist and are inside.
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  neighbours_.assign(cells, 0);
  for (int iy = 0; iy < n_; ++iy)
    for (int ix = 0; ix < n_; ++ix)
      for (int k = 0; k < 8; ++k)
        if (in_grid(ix + kDx[k], iy + kDy[k]) && inside(ix + kDx[k], iy + kDy[k]))
          neighbours_[static_cast<std::size_t>(index(ix, iy))] |=
              static_cast<std::uint8_t>(1u << k);
}

int HeightField::column_of(double x_mm) const {
  return static_cast<int>(std::floor((x_mm + half_extent_mm_) / cell_mm_));
}
int HeightField::row_of(double y_mm) const {
  return static_cast<int>(std::floor((y_mm + half_extent_mm_) / cell_mm_));
}

std::optional<int> HeightField::cell_at(double x_mm, double y_mm) const {
  const int ix = column_of(x_mm), iy = row_of(y_mm);
  if (!in_grid(ix, iy) || !inside(ix, iy)) return std::nullopt;
  return index(ix, iy);
}

double HeightField::height_at_mm(double x_mm, double y_mm) const {
  const auto c = cell_at(x_mm, y_mm);
  return c ? height_mm(*c) : 0.0;
}

MassQuanta HeightField::quanta_for_height(double h_mm) const {
  if (h_mm <= 0.0) return 0;
  return static_cast<MassQuanta>(h_mm / mm_per_quantum_);
}

void HeightField::mark_with_neighbours(int idx) {
  const int ix = idx % n_, iy = idx / n_;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (in_grid(ix + dx, iy + dy) && inside(ix + dx, iy + dy)) mark(index(ix + dx, iy + dy));
}

void HeightField::mark_all() {
  for (int i = 0; i < n_ * n_; ++i)
    if (inside_[static_cast<std::size_t>(i)] != 0) mark(i);
  max_dirty_ = true;
}

void HeightField::add(int idx, MassQuanta q) {
  if (q < 0) throw std::invalid_argument("HeightField::add: negative mass");
  if (inside_.at(static_cast<std::size_t>(idx)) == 0)
    throw std::invalid_argument("HeightField::add: cell outside the container");
  if (q == 0) return;
  q_[static_cast<std::size_t>(idx)] += q;
  max_bound_q_ = std::max(max_bound_q_, q_[static_cast<std::size_t>(idx)]);
  total_ += q;
  max_dirty_ = true;
  mark_with_neighbours(idx);
}

MassQuanta HeightField::remove(int idx, MassQuanta q) {
  if (q <= 0) return 0;
  auto& cell = q_.at(static_cast<std::size_t>(idx));
  const MassQuanta r = std::min(q, cell);
  cell -= r;
  total_ -= r;
  max_dirty_ = true;
  mark_with_neighbours(idx);
  return r;
}

double HeightField::max_height_mm() const {
  if (max_dirty_) {
    MassQuanta m = 0;
    for (MassQuanta v : q_) m = std::max(m, v);
    max_height_cache_ = static_cast<double>(m) * mm_per_quantum_;
    max_bound_q_ = m;
    max_dirty_ = false;
  }
  return max_height_cache_;
}

double HeightField::slope_tolerance() const {
  return 2.0 * static_cast<double>(tolerance_q_) * mm_per_quantum_ / cell_mm_;
}

std::size_t HeightField::relax() {
  // Neighbour k of cell i is i + offset[k] where bit k of neighbours_[i] is set (in the
  // grid and inside the container): no divisions or bounds checks in the inner loop. The
  // visiting order and every transfer are those of the plain version (same results).
  const int offset[8] = {1, -1, n_, -n_, n_ + 1, -n_ + 1, n_ - 1, -n_ - 1};
  MassQuanta* const q = q_.data();
  const std::uint8_t* const nbmask = neighbours_.data();
  std::size_t visits = 0;
  while (!work_.empty()) {
    current_.swap(work_);
    work_.clear();
    for (int i : current_) queued_[static_cast<std::size_t>(i)] = 0;
    for (int i : current_) {
      ++visits;
      const MassQuanta qi = q[i];
      if (qi == 0) continue;
      const unsigned mask = nbmask[i];
      MassQuanta excess[8];
      int nb[8];
      int count = 0;
      for (int k = 0; k < 8; ++k) {
        if ((mask & (1u << k)) == 0) continue;
        const int j = i + offset[k];
        const MassQuanta limit = k < 4 ? max_diff_orth_ : max_diff_diag_;
        const MassQuanta e = qi - q[j] - limit;
        if (e > tolerance_q_) {
          excess[count] = e;
          nb[count] = j;
          ++count;
        }
      }
      if (count == 0) continue;
      // Share each excess with the cell itself so a pit with several low neighbours is
      // not over-drawn: t_j = e_j / (count + 1).
      for (int c = 0; c < count; ++c) {
        const MassQuanta t = excess[c] / (count + 1);
        q[i] -= t;
        q[nb[c]] += t;
        mark(nb[c]);
      }
      mark(i);
      // Uphill neighbours may now be too steep towards i.
      for (int k = 0; k < 8; ++k)
        if ((mask & (1u << k)) != 0) mark(i + offset[k]);
      max_dirty_ = true;
    }
  }
  return visits;
}

double HeightField::max_neighbour_slope() const {
  double worst = 0.0;
  for (int iy = 0; iy < n_; ++iy)
    for (int ix = 0; ix < n_; ++ix) {
      if (!inside(ix, iy)) continue;
      const double hi = height_mm(index(ix, iy));
      const int dx[4] = {1, 0, 1, 1}, dy[4] = {0, 1, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int jx = ix + dx[k], jy = iy + dy[k];
        if (!in_grid(jx, jy) || !inside(jx, jy)) continue;
        const double d = (k < 2 ? 1.0 : std::numbers::sqrt2) * cell_mm_;
        worst = std::max(worst, std::abs(hi - height_mm(index(jx, jy))) / d);
      }
    }
  return worst;
}

}  // namespace granular::world
