#include "tk/photo/descriptor_dots.hpp"

#include <immintrin.h>

#include <Eigen/Core>
#include <algorithm>
#include <stdexcept>

namespace tk::photo {
namespace {

constexpr int kDims = 128;

void PortableDots(const float* a, int m, const float* b, int n, float* out) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> ma(a, m, kDims);
  const Eigen::Map<const RowMajor> mb(b, n, kDims);
  Eigen::Map<RowMajor> mo(out, m, n);
  mo.noalias() = ma * mb.transpose();
}

#if defined(__x86_64__) && defined(__GNUC__)
#define TK_HAVE_AVX2_KERNEL 1

// The four sums of x0..x3 (8 lanes each) as one 4-lane vector.
__attribute__((target("avx2,fma"))) inline __m128 Sum4(__m256 x0, __m256 x1, __m256 x2, __m256 x3) {
  const __m256 s = _mm256_hadd_ps(_mm256_hadd_ps(x0, x1), _mm256_hadd_ps(x2, x3));
  return _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
}

__attribute__((target("avx2,fma"))) inline float Dot(const float* x, const float* y) {
  __m256 acc = _mm256_setzero_ps();
  for (int k = 0; k < kDims; k += 8) acc = _mm256_fmadd_ps(_mm256_loadu_ps(x + k), _mm256_loadu_ps(y + k), acc);
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps(acc, 1));
  const __m128 h = _mm_hadd_ps(s, s);
  return _mm_cvtss_f32(_mm_hadd_ps(h, h));
}

// Blocks of 2 rows of a by 4 rows of b (8 accumulators, 4 + 2 loads per 8 FMAs), over column
// chunks of b that stay in L2 while the rows of a pass.
__attribute__((target("avx2,fma"))) void Avx2Dots(const float* a, int m, const float* b, int n, float* out) {
  constexpr int kChunk = 256;  // rows of b: 128 KB
  for (int j0 = 0; j0 < n; j0 += kChunk) {
    const int j1 = std::min(n, j0 + kChunk);
    int i = 0;
    for (; i + 2 <= m; i += 2) {
      const float* a0 = a + static_cast<long>(i) * kDims;
      const float* a1 = a0 + kDims;
      float* o0 = out + static_cast<long>(i) * n;
      float* o1 = o0 + n;
      int j = j0;
      for (; j + 4 <= j1; j += 4) {
        const float* b0 = b + static_cast<long>(j) * kDims;
        __m256 c00 = _mm256_setzero_ps(), c01 = c00, c02 = c00, c03 = c00;
        __m256 c10 = c00, c11 = c00, c12 = c00, c13 = c00;
        for (int k = 0; k < kDims; k += 8) {
          const __m256 x0 = _mm256_loadu_ps(a0 + k), x1 = _mm256_loadu_ps(a1 + k);
          __m256 y = _mm256_loadu_ps(b0 + k);
          c00 = _mm256_fmadd_ps(x0, y, c00);
          c10 = _mm256_fmadd_ps(x1, y, c10);
          y = _mm256_loadu_ps(b0 + kDims + k);
          c01 = _mm256_fmadd_ps(x0, y, c01);
          c11 = _mm256_fmadd_ps(x1, y, c11);
          y = _mm256_loadu_ps(b0 + 2 * kDims + k);
          c02 = _mm256_fmadd_ps(x0, y, c02);
          c12 = _mm256_fmadd_ps(x1, y, c12);
          y = _mm256_loadu_ps(b0 + 3 * kDims + k);
          c03 = _mm256_fmadd_ps(x0, y, c03);
          c13 = _mm256_fmadd_ps(x1, y, c13);
        }
        _mm_storeu_ps(o0 + j, Sum4(c00, c01, c02, c03));
        _mm_storeu_ps(o1 + j, Sum4(c10, c11, c12, c13));
      }
      for (; j < j1; ++j) {
        const float* bj = b + static_cast<long>(j) * kDims;
        o0[j] = Dot(a0, bj);
        o1[j] = Dot(a1, bj);
      }
    }
    for (; i < m; ++i) {
      const float* ai = a + static_cast<long>(i) * kDims;
      for (int j = j0; j < j1; ++j) out[static_cast<long>(i) * n + j] = Dot(ai, b + static_cast<long>(j) * kDims);
    }
  }
}
#endif

}  // namespace

bool HasAvx2Kernel() {
#ifdef TK_HAVE_AVX2_KERNEL
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

void DescriptorDots(const float* a, int m, const float* b, int n, float* out, DotKernel kernel) {
  if (m <= 0 || n <= 0) return;
  if (kernel == DotKernel::kBest) kernel = HasAvx2Kernel() ? DotKernel::kAvx2 : DotKernel::kPortable;
  if (kernel == DotKernel::kAvx2) {
    if (!HasAvx2Kernel()) throw std::runtime_error("DescriptorDots: this CPU has no AVX2 and FMA");
#ifdef TK_HAVE_AVX2_KERNEL
    Avx2Dots(a, m, b, n, out);
    return;
#endif
  }
  PortableDots(a, m, b, n, out);
}

}  // namespace tk::photo
