// The row-softmax kernels of every instruction set this CPU has, against the softmax in double
// precision: row lengths around the vector widths (the padded tail), strided rows, a scale, key
// masks (all, some, none valid), and rows whose values spread beyond the range of the exp.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "gohome/kernels/gemm.hpp"
#include "gohome/kernels/softmax.hpp"

using namespace gohome::kernels;

namespace {

struct SoftmaxKernel {
  Isa isa;
  void (*run)(const SoftmaxArgs&);
};
const std::array<SoftmaxKernel, 3> kSoftmaxKernels{{{Isa::Generic, softmax_rows_generic},
                                                    {Isa::Avx2Fma, softmax_rows_avx2},
                                                    {Isa::Avx512, softmax_rows_avx512}}};

// softmax(scale x) over the valid entries, 0 elsewhere; all zeros without a valid entry.
std::vector<double> reference(const float* x, int n, float scale, const uint8_t* valid) {
  std::vector<double> out(n, 0.0);
  double top = -INFINITY;
  for (int j = 0; j < n; ++j)
    if (!valid || valid[j]) top = std::max(top, double(x[j]) * scale);
  if (std::isinf(top)) return out;
  double sum = 0;
  for (int j = 0; j < n; ++j)
    if (!valid || valid[j]) sum += out[j] = std::exp(double(x[j]) * scale - top);
  for (double& v : out) v /= sum;
  return out;
}

}  // namespace

TEST(Softmax, EveryKernelOfThisCpuMatchesDoublePrecision) {
  int tested = 0;
  for (const SoftmaxKernel& kernel : kSoftmaxKernels) {
    if (!cpu_supports(kernel.isa)) {
      std::printf("softmax kernel %s: not supported by this CPU, skipped\n", isa_name(kernel.isa));
      continue;
    }
    ++tested;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-8.0f, 8.0f);
    for (const int n : {1, 3, 4, 7, 8, 9, 15, 16, 17, 33, 64, 118, 130}) {
      for (const int mask : {0, 1, 2, 3}) {  // none, some, one, no entry valid
        const int rows = 4, stride = n + 3;
        std::vector<float> x(rows * stride);
        for (float& v : x) v = u(rng);
        x[0] = 60.0f;  // a spread of 120 after the scale: exp(-120) underflows to 0 in float
        std::vector<uint8_t> valid(n, 1);
        if (mask == 1)
          for (int j = 0; j < n; ++j) valid[j] = j % 3 != 1;
        if (mask == 2)
          for (int j = 0; j < n; ++j) valid[j] = j == n / 2;
        if (mask == 3)
          for (int j = 0; j < n; ++j) valid[j] = 0;
        const std::vector<float> before = x;
        const float scale = 0.25f * (1 + n % 3);
        kernel.run({x.data(), stride, rows, n, scale, mask ? valid.data() : nullptr});
        for (int r = 0; r < rows; ++r) {
          const auto want = reference(&before[r * stride], n, scale, mask ? valid.data() : nullptr);
          double worst = 0, total = 0;
          for (int j = 0; j < n; ++j) {
            const float got = x[r * stride + j];
            ASSERT_TRUE(std::isfinite(got)) << isa_name(kernel.isa) << " n=" << n;
            worst = std::max(worst, std::abs(want[j] - got));
            total += got;
            if (mask && !valid[j]) EXPECT_EQ(got, 0.0f) << "masked key " << j;
          }
          EXPECT_LT(worst, 1e-6) << isa_name(kernel.isa) << " n=" << n << " mask=" << mask;
          if (mask == 3) EXPECT_EQ(total, 0.0) << "no valid key: all zeros";
          else EXPECT_NEAR(total, 1.0, 1e-5) << isa_name(kernel.isa) << " n=" << n;
          for (int j = n; j < stride; ++j)  // past the row: untouched
            EXPECT_EQ(x[r * stride + j], before[r * stride + j]) << isa_name(kernel.isa);
        }
      }
    }
  }
  EXPECT_GE(tested, 1);
}

TEST(Softmax, DispatcherRunsTheActiveKernel) {
  std::vector<float> a(37), b;
  for (size_t j = 0; j < a.size(); ++j) a[j] = std::sin(0.7 * j) * 5;
  b = a;
  softmax_rows({a.data(), 37, 1, 37, 0.5f, nullptr});
  const Isa active = active_isa();
  void (*run)(const SoftmaxArgs&) = active == Isa::Avx512 ? softmax_rows_avx512
                                    : active == Isa::Avx2Fma ? softmax_rows_avx2 : softmax_rows_generic;
  run({b.data(), 37, 1, 37, 0.5f, nullptr});
  EXPECT_EQ(a, b);
}
