#include "granular/world/initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace granular::world {

InitialLayout parse_initial_layout(const std::string& name) {
  if (name == "even_layer") return InitialLayout::even_layer;
  if (name == "patches") return InitialLayout::patches;
  if (name == "streaks") return InitialLayout::streaks;
  if (name == "spread_piles") return InitialLayout::spread_piles;
  if (name == "random") return InitialLayout::random;
  throw std::invalid_argument("unknown initial layout '" + name +
                              "' (even_layer, patches, streaks, spread_piles, random)");
}

const char* to_string(InitialLayout layout) {
  switch (layout) {
    case InitialLayout::even_layer:
      return "even_layer";
    case InitialLayout::patches:
      return "patches";
    case InitialLayout::streaks:
      return "streaks";
    case InitialLayout::spread_piles:
      return "spread_piles";
    case InitialLayout::random:
      return "random";
  }
  return "?";
}

namespace {

double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  double t = len2 > 0 ? ((px - ax) * vx + (py - ay) * vy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (ax + t * vx), py - (ay + t * vy));
}

}  // namespace

InitialLayout generate_initial_state(HeightField& field, InitialLayout layout, double total_mass_mg,
                                     std::uint64_t seed) {
  if (field.total_quanta() != 0)
    throw std::invalid_argument("generate_initial_state: field not empty");
  const MassQuanta total = to_quanta(total_mass_mg);
  std::mt19937_64 rng(seed ^ 0x5eed1a7e0ull);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uni = [&](double a, double b) { return a + (b - a) * u01(rng); };
  if (layout == InitialLayout::random)
    layout = static_cast<InitialLayout>(std::uniform_int_distribution<int>(0, 3)(rng));

  const double r_max = field.radius_mm() - 6.0;
  auto random_point = [&](double within) {
    const double r = within * std::sqrt(u01(rng)), a = uni(0, 2 * std::numbers::pi);
    return std::pair{r * std::cos(a), r * std::sin(a)};
  };

  struct Blob {
    double x, y, radius, weight;
  };
  struct Streak {
    double ax, ay, bx, by, width, weight;
  };
  std::vector<Blob> blobs;
  std::vector<Streak> streaks;
  double background = 0.0;
  switch (layout) {
    case InitialLayout::even_layer:
      background = 1.0;
      break;
    case InitialLayout::patches: {
      const int k = std::uniform_int_distribution<int>(2, 5)(rng);
      for (int i = 0; i < k; ++i) {
        auto [x, y] = random_point(r_max - 4.0);
        blobs.push_back({x, y, uni(4.0, 12.0), uni(0.5, 1.0)});
      }
      background = 0.02;
      break;
    }
    case InitialLayout::streaks: {
      const int k = std::uniform_int_distribution<int>(2, 4)(rng);
      for (int i = 0; i < k; ++i) {
        auto [x, y] = random_point(r_max - 8.0);
        const double a = uni(0, std::numbers::pi), len = uni(15.0, 40.0);
        streaks.push_back({x - 0.5 * len * std::cos(a), y - 0.5 * len * std::sin(a),
                           x + 0.5 * len * std::cos(a), y + 0.5 * len * std::sin(a), uni(2.0, 5.0),
                           uni(0.5, 1.0)});
      }
      background = 0.05;
      break;
    }
    case InitialLayout::spread_piles: {
      const int k = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int i = 0; i < k; ++i) {
        auto [x, y] = random_point(r_max - 8.0);
        blobs.push_back({x, y, uni(8.0, 18.0), uni(1.0, 2.0)});
      }
      background = 0.15;
      break;
    }
    case InitialLayout::random:
      break;
  }

  const int n = field.cells_per_side();
  std::vector<double> w(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0.0);
  double sum = 0.0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      if (!field.inside(ix, iy)) continue;
      const double x = field.cell_x_mm(ix), y = field.cell_y_mm(iy);
      double v = background * (layout == InitialLayout::even_layer ? uni(0.9, 1.1) : 1.0);
      for (const auto& b : blobs) {
        const double r = std::hypot(x - b.x, y - b.y) / b.radius;
        if (layout == InitialLayout::spread_piles)
          v += b.weight * std::pow(std::max(0.0, 1.0 - r), 0.7);  // flattened cone
        else
          v += b.weight * std::exp(-0.5 * r * r * 4.0);
      }
      for (const auto& s : streaks) {
        const double d = segment_distance(x, y, s.ax, s.ay, s.bx, s.by) / s.width;
        v += s.weight * std::exp(-0.5 * d * d * 4.0);
      }
      w[static_cast<std::size_t>(field.index(ix, iy))] = v;
      sum += v;
    }
  if (!(sum > 0.0)) throw std::logic_error("generate_initial_state: empty weight field");

  // Distribute the quanta in proportion to the weights; the rounding remainder goes to the
  // heaviest cell so the total is exact.
  MassQuanta placed = 0;
  int heaviest = -1;
  double heaviest_w = -1.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i] <= 0.0) continue;
    const auto q = static_cast<MassQuanta>(std::floor(static_cast<double>(total) * (w[i] / sum)));
    if (q > 0) field.add(static_cast<int>(i), q);
    placed += q;
    if (w[i] > heaviest_w) {
      heaviest_w = w[i];
      heaviest = static_cast<int>(i);
    }
  }
  if (total - placed > 0) field.add(heaviest, total - placed);
  field.mark_all();
  field.relax();
  return layout;
}

}  // namespace granular::world
