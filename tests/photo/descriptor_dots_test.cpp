// The matcher's descriptor dot products: every kernel against a double-precision sum, on sizes
// that leave remainders in both blocking directions and span several column chunks.
#include "tk/photo/descriptor_dots.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

constexpr int kDims = 128;

// Descriptors as the matcher holds them: non-negative, unit length x 512.
std::vector<float> RandomDescriptors(int rows, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> d(static_cast<std::size_t>(rows) * kDims);
  for (int r = 0; r < rows; ++r) {
    double sq = 0;
    for (int k = 0; k < kDims; ++k) {
      const float v = u(*rng);
      d[static_cast<std::size_t>(r) * kDims + k] = v * v;  // skewed like SIFT bins
      sq += static_cast<double>(v) * v * v * v;
    }
    for (int k = 0; k < kDims; ++k) d[static_cast<std::size_t>(r) * kDims + k] *= static_cast<float>(512.0 / std::sqrt(sq));
  }
  return d;
}

void ExpectExact(tk::photo::DotKernel kernel) {
  std::mt19937 rng(7);
  for (const int m : {1, 2, 3, 7}) {
    for (const int n : {1, 3, 4, 5, 257, 517}) {
      const auto a = RandomDescriptors(m, &rng);
      const auto b = RandomDescriptors(n, &rng);
      std::vector<float> out(static_cast<std::size_t>(m) * n, -1.0f);
      tk::photo::DescriptorDots(a.data(), m, b.data(), n, out.data(), kernel);
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < n; ++j) {
          double sum = 0;
          for (int k = 0; k < kDims; ++k) sum += static_cast<double>(a[i * kDims + k]) * b[j * kDims + k];
          // Float sums of 128 products of unit-x-512 vectors: a few ulps of 512^2.
          ASSERT_NEAR(out[static_cast<std::size_t>(i) * n + j], sum, 512.0 * 512.0 * 1e-6)
              << "m " << m << " n " << n << " at " << i << ", " << j;
        }
      }
    }
  }
}

TEST(DescriptorDots, PortableKernelMatchesTheDoubleSum) { ExpectExact(tk::photo::DotKernel::kPortable); }

TEST(DescriptorDots, Avx2KernelMatchesTheDoubleSum) {
  if (!tk::photo::HasAvx2Kernel()) GTEST_SKIP() << "this CPU has no AVX2 and FMA: the kernel cannot run here";
  ExpectExact(tk::photo::DotKernel::kAvx2);
}

TEST(DescriptorDots, EmptyInputsWriteNothing) {
  std::vector<float> a(kDims, 1.0f), out(1, -1.0f);
  tk::photo::DescriptorDots(a.data(), 1, nullptr, 0, out.data());
  tk::photo::DescriptorDots(nullptr, 0, a.data(), 1, out.data());
  EXPECT_EQ(out[0], -1.0f);
}

}  // namespace
