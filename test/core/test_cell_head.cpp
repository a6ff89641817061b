// The cell-head kernels of every instruction set this CPU has, against the head computed in
// double precision from its definition (kernels/cell_head.hpp): hidden sizes that are not a
// multiple of the vector width (zero padding), cells without a pixel (slot -1 reads zeros),
// cell counts that leave a short last block, strided rows, and the refusals of the dispatcher.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gemm.hpp"

using namespace gohome::kernels;

namespace {

struct HeadKernel {
  Isa isa;
  int width;
  void (*run)(const CellHeadArgs&);
};
const std::array<HeadKernel, 3> kHeadKernels{{{Isa::Generic, 4, cell_head_generic},
                                              {Isa::Avx2Fma, 8, cell_head_avx2},
                                              {Isa::Avx512, 16, cell_head_avx512}}};

struct Case {
  int n, feat_dim, geom_dim, hidden, slots;
  std::vector<float> feats, geom, image, w_hidden, b_hidden, w_out;
  std::vector<int32_t> slot;
  float b_out;
  static constexpr int kFeatStride = 3, kGeomStride = 2, kImageStride = 1;  // extra floats per row

  Case(int n_, int fd, int gd, int h, unsigned seed) : n(n_), feat_dim(fd), geom_dim(gd), hidden(h), slots(n_ / 3 + 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const int in = 2 * fd + gd;
    feats.resize(static_cast<size_t>(n) * (fd + kFeatStride));
    geom.resize(static_cast<size_t>(n) * (gd + kGeomStride));
    image.resize(static_cast<size_t>(slots) * (fd + kImageStride));
    w_hidden.resize(static_cast<size_t>(h) * in);
    b_hidden.resize(h);
    w_out.resize(h);
    for (auto* v : {&feats, &geom, &image, &w_hidden, &b_hidden, &w_out})
      for (float& x : *v) x = u(rng);
    for (float& x : feats) x = std::max(0.0f, x);  // R_features are ReLU outputs
    b_out = u(rng);
    slot.resize(n);
    for (int i = 0; i < n; ++i) slot[i] = i % 7 == 3 ? -1 : static_cast<int32_t>(rng() % slots);
  }
  double reference(int i) const {
    const int in = 2 * feat_dim + geom_dim;
    std::vector<double> x(in, 0.0);
    for (int j = 0; j < feat_dim; ++j) {
      x[j] = feats[static_cast<size_t>(i) * (feat_dim + kFeatStride) + j];
      if (slot[i] >= 0) x[feat_dim + j] = image[static_cast<size_t>(slot[i]) * (feat_dim + kImageStride) + j];
    }
    for (int j = 0; j < geom_dim; ++j) x[2 * feat_dim + j] = geom[static_cast<size_t>(i) * (geom_dim + kGeomStride) + j];
    double z = b_out;
    for (int o = 0; o < hidden; ++o) {
      double a = b_hidden[o];
      for (int j = 0; j < in; ++j) a += double(w_hidden[static_cast<size_t>(o) * in + j]) * x[j];
      z += double(w_out[o]) * std::max(0.0, a);
    }
    return 1.0 / (1.0 + std::exp(-z));
  }
  CellHeadArgs args(const CellHeadWeights& w, float* prob) const {
    return {feats.data(), feat_dim + kFeatStride, geom.data(), geom_dim + kGeomStride, slot.data(),
            image.data(), feat_dim + kImageStride, w.data(), w.hidden_padded(), w.b_out(), prob, n,
            feat_dim, geom_dim};
  }
};

}  // namespace

TEST(CellHead, EveryKernelOfThisCpuMatchesDoublePrecision) {
  int tested = 0;
  for (const HeadKernel& kernel : kHeadKernels) {
    if (!cpu_supports(kernel.isa)) {
      std::printf("cell-head kernel %s: not supported by this CPU, skipped\n", isa_name(kernel.isa));
      continue;
    }
    ++tested;
    unsigned seed = 11;
    for (const int hidden : {1, 5, 16, 20, 33, 64}) {
      if (!CellHeadWeights::fits(hidden, kernel.width)) continue;  // 33 and 64 fit only wider vectors
      for (const int n : {1, 7, 8, 9, 100, 643}) {
        for (const int fd : {3, 8}) {
          const Case c(n, fd, 6, hidden, seed++);
          const CellHeadWeights w(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), c.b_out, hidden,
                                  2 * fd + 6, kernel.width);
          ASSERT_EQ(w.hidden_padded() % kernel.width, 0);
          std::vector<float> prob(n + 5, -7.0f);
          kernel.run(c.args(w, prob.data()));
          double worst = 0;
          for (int i = 0; i < n; ++i) {
            ASSERT_TRUE(std::isfinite(prob[i])) << isa_name(kernel.isa);
            worst = std::max(worst, std::abs(c.reference(i) - prob[i]));
          }
          for (int i = n; i < n + 5; ++i) EXPECT_EQ(prob[i], -7.0f) << "past the end";
          EXPECT_LT(worst, 2e-6) << isa_name(kernel.isa) << " hidden=" << hidden << " n=" << n << " fd=" << fd;
        }
      }
    }
  }
  EXPECT_GE(tested, 1);
}

TEST(CellHead, SaturatedLogitsStayInZeroOne) {
  // Huge pre-activations: the sigmoid's exp is clamped, so 0 and 1 come out, never NaN.
  for (const HeadKernel& kernel : kHeadKernels) {
    if (!cpu_supports(kernel.isa)) continue;
    Case c(20, 8, 6, 16, 3);
    for (float& x : c.w_out) x = 1e4f;
    const CellHeadWeights up(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), 1e6f, 16, 22, kernel.width);
    for (float& x : c.w_out) x = -1e4f;
    const CellHeadWeights down(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), -1e6f, 16, 22, kernel.width);
    std::vector<float> p(20);
    kernel.run(c.args(up, p.data()));
    for (float v : p) EXPECT_EQ(v, 1.0f) << isa_name(kernel.isa);
    kernel.run(c.args(down, p.data()));
    for (float v : p) {
      EXPECT_GE(v, 0.0f) << isa_name(kernel.isa);
      EXPECT_LT(v, 1e-30f) << isa_name(kernel.isa);
    }
  }
}

TEST(CellHead, DispatcherRunsTheActiveKernelAndRefusesMismatches) {
  const Case c(50, 8, 6, 16, 9);
  const CellHeadWeights w(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), c.b_out, 16, 22);
  EXPECT_EQ(w.width(), panel_width());
  std::vector<float> got(50), want(50);
  cell_head(w, c.args(w, got.data()));
  const Isa active = active_isa();
  void (*run)(const CellHeadArgs&) = active == Isa::Avx512 ? cell_head_avx512
                                     : active == Isa::Avx2Fma ? cell_head_avx2 : cell_head_generic;
  run(c.args(w, want.data()));
  EXPECT_EQ(got, want);

  // Weights packed for another width, inputs that do not add up, empty weights: ConfigError.
  const int other = panel_width() == 4 ? 8 : 4;
  const CellHeadWeights wrong_width(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), c.b_out, 16, 22, other);
  EXPECT_THROW(cell_head(wrong_width, c.args(wrong_width, got.data())), gohome::ConfigError);
  CellHeadArgs bad = c.args(w, got.data());
  bad.geom_dim = 5;
  EXPECT_THROW(cell_head(w, bad), gohome::ConfigError);
  EXPECT_THROW(cell_head(CellHeadWeights(), c.args(w, got.data())), gohome::ConfigError);
  // Too many hidden units for the registers: refused when packing.
  EXPECT_FALSE(CellHeadWeights::fits(CellHeadWeights::kMaxVectors * 4 + 1, 4));
  EXPECT_THROW(CellHeadWeights(c.w_hidden.data(), c.b_hidden.data(), c.w_out.data(), 0.0f,
                               CellHeadWeights::kMaxVectors * 4 + 1, 22, 4),
               gohome::ConfigError);
}
