// The GRU gate kernels of every instruction set this CPU has, against the gates computed in
// double precision with std::exp and std::tanh: channel counts that are not multiples of the
// vector width (the tail path), strided rows, and pre-activations from tiny to beyond the
// clamping range of the kernels' exp.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/gemm.hpp"

using namespace gohome::kernels;

namespace {

struct GateKernel {
  Isa isa;
  void (*run)(const GruGatesArgs&);
};
const std::array<GateKernel, 3> kGateKernels{{{Isa::Generic, gru_gates_generic},
                                              {Isa::Avx2Fma, gru_gates_avx2},
                                              {Isa::Avx512, gru_gates_avx512}}};

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

TEST(GruGates, EveryKernelOfThisCpuMatchesDoublePrecision) {
  int tested = 0;
  for (const GateKernel& kernel : kGateKernels) {
    if (!cpu_supports(kernel.isa)) {
      std::printf("gate kernel %s: not supported by this CPU, skipped\n", isa_name(kernel.isa));
      continue;
    }
    ++tested;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-6.0f, 6.0f);
    const std::array<float, 10> extremes{0.0f, 1e-7f, -1e-4f, 0.3f, 40.0f, -40.0f, 95.0f, -95.0f, 1e6f, -1e6f};
    for (const int c : {1, 3, 16, 21, 64, 67}) {
      const int rows = 5, gi_stride = 3 * c + 2, gh_stride = 3 * c + 1, h_stride = c + 3;
      std::vector<float> gi(rows * gi_stride), gh(rows * gh_stride), h(rows * h_stride);
      for (float& x : gi) x = u(rng);
      for (float& x : gh) x = u(rng);
      for (float& x : h) x = u(rng) / 6.0f;
      for (size_t i = 0; i < extremes.size() && i < gi.size(); ++i) gi[i * 7 % gi.size()] = extremes[i];
      const std::vector<float> gh0 = gh, h0 = h;
      kernel.run({gi.data(), gi_stride, gh.data(), gh_stride, h.data(), h_stride, rows, c});
      double worst = 0;
      for (int b = 0; b < rows; ++b) {
        for (int j = 0; j < c; ++j) {
          const float* i = &gi[b * gi_stride];
          const float* g = &gh0[b * gh_stride];
          const double r = sigmoid(double(i[j]) + g[j]);
          const double z = sigmoid(double(i[c + j]) + g[c + j]);
          const double n = std::tanh(double(i[2 * c + j]) + r * g[2 * c + j]);
          const double want = n + z * (h0[b * h_stride + j] - n);
          const float got = h[b * h_stride + j];
          ASSERT_TRUE(std::isfinite(got)) << isa_name(kernel.isa) << " c=" << c;
          worst = std::max(worst, std::abs(want - got));
        }
        for (int j = c; j < h_stride; ++j)  // past the row: untouched
          EXPECT_EQ(h[b * h_stride + j], h0[b * h_stride + j]) << isa_name(kernel.isa);
      }
      EXPECT_LT(worst, 2e-6) << isa_name(kernel.isa) << " c=" << c;
    }
  }
  EXPECT_GE(tested, 1);  // the generic kernel runs everywhere
}

TEST(GruGates, DispatcherRunsTheActiveKernel) {
  const int c = 8;
  std::vector<float> gi(3 * c, 0.5f), gh(3 * c, -0.25f), h(c, 0.1f);
  std::vector<float> gh2 = gh, h2 = h;
  gru_gates({gi.data(), 3 * c, gh.data(), 3 * c, h.data(), c, 1, c});
  const auto active = active_isa();
  void (*run)(const GruGatesArgs&) = active == Isa::Avx512 ? gru_gates_avx512 : active == Isa::Avx2Fma ? gru_gates_avx2 : gru_gates_generic;
  run({gi.data(), 3 * c, gh2.data(), 3 * c, h2.data(), c, 1, c});
  for (int j = 0; j < c; ++j) EXPECT_EQ(h[j], h2[j]);
  const double r = sigmoid(0.25), z = sigmoid(0.25), n = std::tanh(0.5 - 0.25 * r);
  EXPECT_NEAR(h[0], n + z * (0.1 - n), 2e-6);
}
