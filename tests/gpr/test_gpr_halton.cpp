// The Halton (van der Corput) sequence against values worked out by hand: index 0 is 0 and
// the sequence proper starts at index 1, as the GP fit and the inverse solver use it.
#include <gtest/gtest.h>

#include "granular/gpr/halton.hpp"

namespace granular::gpr {
namespace {

TEST(GprHalton, Base2MirrorsTheBinaryDigits) {
  EXPECT_EQ(halton(0, 2), 0.0);
  EXPECT_EQ(halton(1, 2), 0.5);
  EXPECT_EQ(halton(2, 2), 0.25);
  EXPECT_EQ(halton(3, 2), 0.75);
  EXPECT_EQ(halton(4, 2), 0.125);
  EXPECT_EQ(halton(5, 2), 0.625);
  EXPECT_EQ(halton(6, 2), 0.375);
  EXPECT_EQ(halton(7, 2), 0.875);
}

TEST(GprHalton, Base3AndBase5) {
  EXPECT_DOUBLE_EQ(halton(1, 3), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(halton(2, 3), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(halton(3, 3), 1.0 / 9.0);
  EXPECT_DOUBLE_EQ(halton(4, 3), 4.0 / 9.0);
  EXPECT_DOUBLE_EQ(halton(5, 3), 7.0 / 9.0);
  EXPECT_DOUBLE_EQ(halton(1, 5), 0.2);
  EXPECT_DOUBLE_EQ(halton(6, 5), 0.2 + 0.04);
}

TEST(GprHalton, StaysInTheUnitInterval) {
  for (std::size_t base : {2U, 3U, 5U, 7U, 53U})
    for (std::size_t i = 1; i < 2000; ++i) {
      const double u = halton(i, base);
      EXPECT_GT(u, 0.0);
      EXPECT_LT(u, 1.0);
    }
}

}  // namespace
}  // namespace granular::gpr
