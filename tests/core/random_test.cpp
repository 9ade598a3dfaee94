#include "tk/core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tk::core {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Bits(), b.Bits());
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(7);
  constexpr int kN = 200000;
  double sum_u = 0, sum_n = 0, sum_n2 = 0;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum_u += u;
    const double n = rng.Normal();
    sum_n += n;
    sum_n2 += n * n;
  }
  // 5 sigma of the sample-mean error for N = 2e5.
  EXPECT_NEAR(sum_u / kN, 0.5, 5 * std::sqrt(1.0 / 12 / kN));
  EXPECT_NEAR(sum_n / kN, 0.0, 5 * std::sqrt(1.0 / kN));
  EXPECT_NEAR(sum_n2 / kN, 1.0, 5 * std::sqrt(2.0 / kN));
}

TEST(Rng, IndexStaysInRange) {
  Rng rng(3);
  int counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 50000; ++i) {
    const auto k = rng.Index(5);
    ASSERT_LT(k, 5u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(Rng, StreamsAreIndependentOfEachOther) {
  Rng s0 = Rng::ForStream(1, 0), s1 = Rng::ForStream(1, 1), s0b = Rng::ForStream(1, 0);
  EXPECT_NE(s0.Bits(), s1.Bits());
  s0 = Rng::ForStream(1, 0);
  EXPECT_EQ(s0.Bits(), s0b.Bits());
}

}  // namespace
}  // namespace tk::core
