#pragma once
// Dot products of two sets of 128-float SIFT descriptors, the core of the exact (brute-force)
// matcher: out[i * n + j] = a_i . b_j for rows a_0..a_{m-1} and b_0..b_{n-1}, both row-major.
//
// On a CPU with AVX2 and FMA a hand-blocked kernel runs (about twice the speed of Eigen's GEMM
// built for the x86-64 baseline, which is all a portable binary may assume); elsewhere Eigen's.
// Why not Eigen built for AVX2 in one translation unit: its templates, instantiated there and
// in the baseline units under the same names, would be merged by the linker into one or the
// other (an ODR violation that either loses the speed or runs AVX2 code on any CPU).

namespace tk::photo {

enum class DotKernel { kBest, kPortable, kAvx2 };

// kBest picks kAvx2 where the CPU has it. kAvx2 on a CPU without it throws.
void DescriptorDots(const float* a, int m, const float* b, int n, float* out,
                    DotKernel kernel = DotKernel::kBest);

// Whether this CPU runs the AVX2 kernel.
bool HasAvx2Kernel();

}  // namespace tk::photo
