// The product kernels of every instruction set this CPU has, against double-precision loops:
// odd sizes (not multiples of the panel width or the row block), bias, accumulate, relu, and a
// strided output block. The dispatcher's choice follows the CPU and GOHOME_KERNEL.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/kernels/gemm.hpp"

using namespace gohome::kernels;

namespace {

struct Kernel {
  Isa isa;
  int width;
  void (*run)(const GemmArgs&);
};
const std::array<Kernel, 3> kKernels{{{Isa::Generic, 4, gemm_generic},
                                      {Isa::Avx2Fma, 8, gemm_avx2},
                                      {Isa::Avx512, 16, gemm_avx512}}};

std::vector<float> random_values(size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

}  // namespace

TEST(Gemm, EveryKernelOfThisCpuMatchesScalarLoops) {
  int tested = 0;
  for (const Kernel& kernel : kKernels) {
    if (!cpu_supports(kernel.isa)) {
      std::printf("kernel %s: not supported by this CPU, skipped\n", isa_name(kernel.isa));
      continue;
    }
    ++tested;
    std::mt19937 rng(11);
    for (const auto& [m, k, n] : {std::array<int, 3>{1, 1, 1}, {7, 5, 3}, {37, 64, 192},
                                   {130, 129, 17}, {24, 128, 64}, {50, 22, 16}, {3, 70, 9},
                                   {10, 64, 384}, {118, 192, 64}, {13, 9, 8}, {29, 64, 64}, {61, 3, 40}}) {
      const std::vector<float> a = random_values(size_t(m) * k, rng), w = random_values(size_t(n) * k, rng),
                               bias = random_values(n, rng);
      const PackedMatrix packed(w.data(), n, k, k, kernel.width);
      ASSERT_EQ(packed.width(), kernel.width);
      ASSERT_EQ(packed.panels(), (n + kernel.width - 1) / kernel.width);
      const int ld = n + 5;  // y is a block of a wider matrix, from column 2
      std::vector<float> before = random_values(size_t(m) * ld, rng);
      std::vector<float> y = before, acc = before, rel(size_t(m) * n);
      auto args = [&](float* out, std::ptrdiff_t ldy, const float* b, bool accumulate, bool relu) {
        return GemmArgs{a.data(), k, m, k, packed.data(), packed.panels(), b, out, ldy, n, accumulate, relu};
      };
      kernel.run(args(y.data() + 2, ld, bias.data(), false, false));
      kernel.run(args(acc.data() + 2, ld, nullptr, true, false));
      kernel.run(args(rel.data(), n, bias.data(), false, true));
      double worst = 0;
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < n; ++j) {
          double s = 0;
          for (int q = 0; q < k; ++q) s += double(a[i * k + q]) * w[j * k + q];
          worst = std::max(worst, std::abs(s + bias[j] - y[i * ld + j + 2]));
          worst = std::max(worst, std::abs(s + before[i * ld + j + 2] - acc[i * ld + j + 2]));
          worst = std::max(worst, std::abs(std::max(0.0, s + bias[j]) - rel[i * n + j]));
        }
        for (int j : {0, 1, n + 2, n + 3, n + 4}) {  // outside the block: untouched
          EXPECT_EQ(y[i * ld + j], before[i * ld + j]) << isa_name(kernel.isa);
          EXPECT_EQ(acc[i * ld + j], before[i * ld + j]) << isa_name(kernel.isa);
        }
      }
      EXPECT_LT(worst, 1e-4 * std::max(1, k)) << isa_name(kernel.isa) << " " << m << "x" << k << "x" << n;
    }
  }
  EXPECT_GE(tested, 1);  // the generic kernel runs everywhere
}

TEST(Gemm, DispatcherFollowsTheCpuOrTheEnvironment) {
  const char* forced = std::getenv("GOHOME_KERNEL");
  const Isa isa = active_isa();
  std::printf("active kernel: %s (GOHOME_KERNEL=%s)\n", isa_name(isa), forced ? forced : "");
  EXPECT_TRUE(cpu_supports(isa));
  if (forced && *forced) {
    EXPECT_EQ(std::string(isa_name(isa)), forced);
  } else {
    const Isa best = cpu_supports(Isa::Avx512) ? Isa::Avx512
                     : cpu_supports(Isa::Avx2Fma) ? Isa::Avx2Fma : Isa::Generic;
    EXPECT_EQ(isa, best);
  }
  EXPECT_EQ(panel_width(), isa == Isa::Avx512 ? 16 : isa == Isa::Avx2Fma ? 8 : 4);
}

// The core build the loader chose (glibc-hwcaps, CMakeLists.txt): the best one this CPU runs, or,
// where a ctest entry keeps the loader below a level (GLIBC_TUNABLES), the best one up to that
// level (GOHOME_EXPECT_BUILD_LEVEL). The CPU's levels come from the compiler's runtime, not the core.
TEST(Gemm, LoadedCoreBuildIsTheBestThisCpuRunsUpToTheRequestedLevel) {
  const std::string level = build_level();
  const char* requested = std::getenv("GOHOME_EXPECT_BUILD_LEVEL");
  std::printf("core built for %s (GOHOME_EXPECT_BUILD_LEVEL=%s)\n", level.c_str(),
              requested ? requested : "");
#if defined(__x86_64__)
  const std::string cap = requested && *requested ? requested : "x86-64-v4";
  ASSERT_TRUE(cap == "x86-64-v4" || cap == "x86-64-v3" || cap == "x86-64") << cap;
  const bool v4 = cap == "x86-64-v4" && __builtin_cpu_supports("x86-64-v4");
  const bool v3 = cap != "x86-64" && __builtin_cpu_supports("x86-64-v3");
#ifdef GOHOME_HWCAPS_BUILT
  EXPECT_EQ(level, v4 ? "x86-64-v4" : v3 ? "x86-64-v3" : "x86-64");
#else
  // One build, with this test's own flags (baseline, or -march=native with GOHOME_NATIVE).
  (void)v4, (void)v3;
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  EXPECT_EQ(level, "x86-64-v4");
#elif defined(__AVX2__) && defined(__FMA__)
  EXPECT_EQ(level, "x86-64-v3");
#else
  EXPECT_EQ(level, "x86-64");
#endif
#endif
#else
  EXPECT_EQ(level, "other");
#endif
}

TEST(Gemm, RefusesWeightsPackedForAnotherKernel) {
  const std::vector<float> w(12, 1.0f), a(4, 1.0f);
  std::vector<float> y(3);
  const int other = panel_width() == 4 ? 8 : 4;
  const PackedMatrix packed(w.data(), 3, 4, 4, other);
  EXPECT_THROW(gemm(a.data(), 4, 1, packed, nullptr, y.data(), 3, false, false), gohome::ConfigError);
  EXPECT_THROW(PackedMatrix(w.data(), 3, 4, 4, 5), gohome::ConfigError);
  const PackedMatrix mine(w.data(), 3, 4, 4);
  gemm(a.data(), 4, 1, mine, nullptr, y.data(), 3, false, false);
  EXPECT_EQ(y, std::vector<float>(3, 4.0f));
  const PackedMatrix copy = mine;  // copies share the aligned panels
  EXPECT_EQ(copy.data(), mine.data());
  EXPECT_EQ(reinterpret_cast<uintptr_t>(mine.data()) % 64, 0u);
}

// A row's result depends on its own inputs only, not on the tile it falls in: the full tiles, the
// short tile after them and the row blocks all run the same sums in the same order. So the rows of
// every prefix of a product equal those of the whole product bit for bit.
TEST(Gemm, RowsAreTheSameInEveryTileHeight) {
  for (const Kernel& kernel : kKernels) {
    if (!cpu_supports(kernel.isa)) continue;
    std::mt19937 rng(3);
    for (const auto& [k, n] : {std::array<int, 2>{64, 64}, {22, 16}, {9, 8}, {64, 384}, {40, 52}}) {
      const int m_max = 61;
      const std::vector<float> a = random_values(size_t(m_max) * k, rng), w = random_values(size_t(n) * k, rng),
                               bias = random_values(n, rng);
      const PackedMatrix packed(w.data(), n, k, k, kernel.width);
      std::vector<float> whole(size_t(m_max) * n);
      kernel.run(GemmArgs{a.data(), k, m_max, k, packed.data(), packed.panels(), bias.data(), whole.data(), n, n,
                          false, true});
      for (int m = 1; m < m_max; ++m) {
        std::vector<float> part(size_t(m) * n);
        kernel.run(GemmArgs{a.data(), k, m, k, packed.data(), packed.panels(), bias.data(), part.data(), n, n,
                            false, true});
        ASSERT_TRUE(std::equal(part.begin(), part.end(), whole.begin()))
            << isa_name(kernel.isa) << " m=" << m << " k=" << k << " n=" << n;
      }
    }
  }
}
