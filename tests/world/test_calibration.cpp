// The silica preset against the paper's observations, to the right order of magnitude
// (within a factor of about two of the paper's ranges). The printed table: world_calibrate.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "granular/world/calibrate.hpp"

namespace gw = granular::world;

namespace {
double mean_of(int n, auto&& f) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += f(static_cast<std::uint64_t>(100 + i));
  return s / n;
}
}  // namespace

TEST(Calibration, ScoopingMatchesThePaperToTheRightOrder) {
  const auto cell = gw::WorldConfig::defaults();
  const double from_1000 =
      mean_of(3, [&](auto s) { return gw::trial_straight_scoop(cell, 1000.0, s); });
  const double from_3000 =
      mean_of(3, [&](auto s) { return gw::trial_straight_scoop(cell, 3000.0, s); });
  const double from_2000 =
      mean_of(3, [&](auto s) { return gw::trial_straight_scoop(cell, 2000.0, s); });
  const double piles_2000 =
      mean_of(3, [&](auto s) { return gw::trial_scoop_after_piles(cell, 2000.0, 2, s); });
  EXPECT_GT(from_1000, 4.0);  // paper 8-11 mg
  EXPECT_LT(from_1000, 22.0);
  EXPECT_GT(from_3000, 60.0);  // paper 120-140 mg
  EXPECT_LT(from_3000, 280.0);
  EXPECT_GT(piles_2000, 60.0);  // paper: about 120 mg possible after pile building
  EXPECT_LT(piles_2000, 300.0);
  EXPECT_GT(piles_2000, 1.3 * from_2000);  // building piles pays
}

TEST(Calibration, ScoopingNoiseIsOfThePapersOrder) {
  // Multiplicative noise of CV 20-30 % on the kept share (the paper's GPR band of 25-40 mg
  // at ~130 mg); the layer itself is the same for every seed.
  const auto cell = gw::WorldConfig::defaults();
  std::vector<double> v;
  for (std::uint64_t s = 300; s < 308; ++s) v.push_back(gw::trial_straight_scoop(cell, 3000.0, s));
  double m = 0, q = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  for (double x : v) q += (x - m) * (x - m) / static_cast<double>(v.size() - 1);
  const double cv = std::sqrt(q) / m;
  EXPECT_GT(cv, 0.08);
  EXPECT_LT(cv, 0.5);
}

TEST(Calibration, BulkPourMatchesThePaperToTheRightOrder) {
  const auto cell = gw::WorldConfig::defaults();
  for (double tilt : {37.5, 45.0}) {
    double in = 0, out = 0;
    for (std::uint64_t s = 200; s < 203; ++s) {
      const auto [i, o] = gw::trial_pour(cell, tilt, 240.0, s);
      in += i / 3;
      out += o / 3;
    }
    EXPECT_GT(in, 300.0);  // the trial's scoop holds about Table 2's 420-660 mg
    EXPECT_LT(in, 800.0 + 1e-9);
    EXPECT_GT(out, 20.0) << tilt;  // paper 45-120 mg at a moderate angle
    EXPECT_LT(out, 240.0) << tilt;
  }
  EXPECT_EQ(gw::trial_pour(cell, 15.0, 240.0, 1).second, 0.0);
}
