// Layers against scalar reference code written from the equations of docs/architecture.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/layers.hpp"

using namespace gohome;
using namespace gohome::nn;

namespace {

RowMatrixXf random_matrix(int rows, int cols, std::mt19937& rng, float scale = 1.0f) {
  std::uniform_real_distribution<float> u(-scale, scale);
  RowMatrixXf m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = u(rng);
  return m;
}
RowVectorXf random_row(int n, std::mt19937& rng, float scale = 1.0f) {
  return random_matrix(1, n, rng, scale);
}

using Dmat = std::vector<std::vector<double>>;
Dmat to_d(const RowMatrixXf& m) {
  Dmat d(m.rows(), std::vector<double>(m.cols()));
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) d[i][j] = m(i, j);
  return d;
}
double sig(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// x W^T + b, rows of x
std::vector<double> ref_linear(const std::vector<double>& x, const RowMatrixXf& w,
                               const RowVectorXf* b) {
  std::vector<double> y(w.rows(), 0.0);
  for (int o = 0; o < w.rows(); ++o) {
    double s = b ? (*b)(o) : 0.0;
    for (int i = 0; i < w.cols(); ++i) s += double(w(o, i)) * x[i];
    y[o] = s;
  }
  return y;
}

std::vector<double> ref_layernorm(const std::vector<double>& x, const LayerNorm& n) {
  double mean = 0, var = 0;
  for (double v : x) mean += v;
  mean /= x.size();
  for (double v : x) var += (v - mean) * (v - mean);
  var /= x.size();
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i)
    y[i] = (x[i] - mean) / std::sqrt(var + n.eps) * n.weight(i) + n.bias(i);
  return y;
}

// One GRUCell step, scalar, straight from the torch equations.
std::vector<double> ref_gru_step(const GRU& g, const std::vector<double>& x,
                                 const std::vector<double>& h) {
  const int c = g.hidden();
  std::vector<double> gi = ref_linear(x, g.weight_ih, &g.bias_ih);
  std::vector<double> gh = ref_linear(h, g.weight_hh, &g.bias_hh);
  std::vector<double> out(c);
  for (int j = 0; j < c; ++j) {
    double r = sig(gi[j] + gh[j]);
    double z = sig(gi[c + j] + gh[c + j]);
    double n = std::tanh(gi[2 * c + j] + r * gh[2 * c + j]);
    out[j] = (1 - z) * n + z * h[j];
  }
  return out;
}

GRU random_gru(int c, int in, std::mt19937& rng) {
  GRU g;
  g.weight_ih = random_matrix(3 * c, in, rng, 0.5f);
  g.weight_hh = random_matrix(3 * c, c, rng, 0.5f);
  g.bias_ih = random_row(3 * c, rng, 0.3f);
  g.bias_hh = random_row(3 * c, rng, 0.3f);
  return g;
}

LayerNorm random_norm(int c, std::mt19937& rng) {
  LayerNorm n;
  n.weight = (random_row(c, rng, 0.5f).array() + 1.0f).matrix();
  n.bias = random_row(c, rng, 0.2f);
  return n;
}

Linear random_linear(int out, int in, std::mt19937& rng, bool bias = true) {
  Linear l;
  l.weight = random_matrix(out, in, rng, 1.0f / std::sqrt(float(in)));
  if (bias) l.bias = random_row(out, rng, 0.2f);
  return l;
}

}  // namespace

TEST(Layers, MatmulNtLargeChunkedAndAccumulate) {
  std::mt19937 rng(1);
  // Big enough to be split in both directions (depth 300: chunks of 96 rows and columns).
  RowMatrixXf a = random_matrix(700, 300, rng), w = random_matrix(250, 300, rng);
  RowMatrixXf y(700, 250), y0 = random_matrix(700, 250, rng);
  matmul_nt(a, w, y);
  RowMatrixXf acc = y0;
  matmul_nt(a, w, acc, /*accumulate=*/true);
  double worst = 0;
  for (int i = 0; i < 700; i += 7)
    for (int j = 0; j < 250; ++j) {
      double s = 0;
      for (int k = 0; k < 300; ++k) s += double(a(i, k)) * w(j, k);
      worst = std::max(worst, std::abs(s - y(i, j)));
      worst = std::max(worst, std::abs(s + y0(i, j) - acc(i, j)));
    }
  EXPECT_LT(worst, 1e-3);
}

// Both paths: the hand-assembled layer (Eigen's product) and the packed one (the product kernel,
// as load() builds it), with and without bias and ReLU; a single output stays unpacked.
TEST(Layers, LinearMatchesScalarLoops) {
  std::mt19937 rng(2);
  for (const auto& [out, in, rows] : {std::array<int, 3>{7, 5, 9}, {37, 19, 23}, {64, 128, 118}, {1, 32, 40}}) {
    for (bool bias : {true, false}) {
      Linear hand = random_linear(out, in, rng, bias);
      Linear packed = hand;
      packed.pack();
      ASSERT_EQ(packed.is_packed(), out > 1);
      ASSERT_FALSE(hand.is_packed());
      RowMatrixXf x = random_matrix(rows, in, rng);
      for (bool relu : {false, true}) {
        for (const Linear* l : {&hand, &packed}) {
          SCOPED_TRACE(std::string(l == &hand ? "hand-assembled" : "packed") + " " + std::to_string(out) + "x" +
                       std::to_string(in) + (bias ? " bias" : "") + (relu ? " relu" : ""));
          RowMatrixXf y = RowMatrixXf::Constant(rows, out, 7.0f);  // every value must be written
          l->apply(x, y, relu);
          for (int i = 0; i < rows; ++i) {
            std::vector<double> xi(x.row(i).data(), x.row(i).data() + in);
            auto ref = ref_linear(xi, l->weight, bias ? &l->bias : nullptr);
            for (int o = 0; o < out; ++o) EXPECT_NEAR(y(i, o), relu ? std::max(0.0, ref[o]) : ref[o], 1e-5);
          }
        }
      }
    }
  }
}

TEST(Layers, LayerNormStatistics) {
  std::mt19937 rng(3);
  LayerNorm n;
  n.weight = RowVectorXf::Ones(64);
  n.bias = RowVectorXf::Zero(64);
  RowMatrixXf x = random_matrix(5, 64, rng, 3.0f);
  x.array() += 10.0f;
  RowMatrixXf y = x;
  n.apply(y);
  for (int i = 0; i < 5; ++i) {
    double mean = y.row(i).cast<double>().mean();
    double var = (y.row(i).cast<double>().array() - mean).square().mean();
    EXPECT_NEAR(mean, 0.0, 1e-5);
    EXPECT_NEAR(var, 1.0, 1e-3);  // eps 1e-5 against a variance of ~3
  }
  LayerNorm m = random_norm(64, rng);
  RowMatrixXf z = x;
  m.apply(z);
  for (int i = 0; i < 5; ++i) {
    auto ref = ref_layernorm(std::vector<double>(x.row(i).data(), x.row(i).data() + 64), m);
    for (int j = 0; j < 64; ++j) EXPECT_NEAR(z(i, j), ref[j], 1e-4);
  }
}

TEST(Layers, Conv1dMatchesTorchDefinition) {
  std::mt19937 rng(4);
  const int in = 5, out = 6, steps = 7, batch = 3;
  Conv1dReLU conv;
  RowMatrixXf w3 = random_matrix(out, in * 3, rng);  // torch (out, in, 3), flattened
  conv.weight = w3;
  conv.bias = random_row(out, rng);
  conv.in_channels = in;
  RowMatrixXf x = random_matrix(batch, steps * in, rng);
  RowMatrixXf y(steps * batch, out), cols(steps * batch, in * 3);
  conv.apply(x, steps, y, cols);
  for (int b = 0; b < batch; ++b)
    for (int t = 0; t < steps; ++t)
      for (int o = 0; o < out; ++o) {
        double s = conv.bias(o);
        for (int i = 0; i < in; ++i)
          for (int k = 0; k < 3; ++k) {
            int tt = t + k - 1;  // padding 1
            if (tt < 0 || tt >= steps) continue;
            s += double(w3(o, i * 3 + k)) * x(b, tt * in + i);
          }
        EXPECT_NEAR(y(t * batch + b, o), std::max(0.0, s), 1e-5) << b << " " << t << " " << o;
      }
}

TEST(Layers, GRUOneStepByHand) {
  // C = 1, in = 1: every gate computed by hand. weight rows r, z, n.
  GRU g;
  g.weight_ih.resize(3, 1);
  g.weight_ih << 0.5f, -1.0f, 2.0f;
  g.weight_hh.resize(3, 1);
  g.weight_hh << 1.5f, 0.25f, -0.5f;
  g.bias_ih.resize(3);
  g.bias_ih << 0.1f, 0.2f, 0.3f;
  g.bias_hh.resize(3);
  g.bias_hh << -0.2f, 0.1f, 0.4f;
  const double x = 0.8, h = -0.6;
  const double r = 1 / (1 + std::exp(-(0.5 * x + 0.1 + 1.5 * h - 0.2)));
  const double z = 1 / (1 + std::exp(-(-1.0 * x + 0.2 + 0.25 * h + 0.1)));
  const double n = std::tanh(2.0 * x + 0.3 + r * (-0.5 * h + 0.4));
  const double expected = (1 - z) * n + z * h;

  RowMatrixXf xin(1, 1), gi(1, 3), hm(1, 1), gh(1, 3);
  xin << float(x);
  hm << float(h);
  g.input_projection(xin, gi);
  g.step(gi, hm, gh, false);
  EXPECT_NEAR(hm(0, 0), expected, 1e-6);

  // From h_0 = 0: the hidden product is only its bias.
  const double r0 = 1 / (1 + std::exp(-(0.5 * x + 0.1 - 0.2)));
  const double z0 = 1 / (1 + std::exp(-(-1.0 * x + 0.2 + 0.1)));
  const double n0 = std::tanh(2.0 * x + 0.3 + r0 * 0.4);
  hm << 123.0f;  // ignored when h_is_zero
  g.step(gi, hm, gh, true);
  EXPECT_NEAR(hm(0, 0), (1 - z0) * n0, 1e-6);
}

TEST(Layers, GRURunBothDirectionsMatchesScalarSteps) {
  std::mt19937 rng(5);
  const int c = 8, in = 5, steps = 6, batch = 4;
  GRU g = random_gru(c, in, rng);
  RowMatrixXf x = random_matrix(steps * batch, in, rng);  // time-major
  RowMatrixXf gi(steps * batch, 3 * c), h(batch, c), gh(batch, 3 * c), states(steps * batch, c);
  g.input_projection(x, gi);
  for (bool reverse : {false, true}) {
    OutMat st = states;
    g.run(gi, steps, batch, reverse, h, gh, &st);
    for (int b = 0; b < batch; ++b) {
      std::vector<double> hr(c, 0.0);
      for (int s = 0; s < steps; ++s) {
        int t = reverse ? steps - 1 - s : s;
        std::vector<double> xt(x.row(t * batch + b).data(), x.row(t * batch + b).data() + in);
        hr = ref_gru_step(g, xt, hr);
        for (int j = 0; j < c; ++j) EXPECT_NEAR(states(t * batch + b, j), hr[j], 1e-5);
      }
      for (int j = 0; j < c; ++j) EXPECT_NEAR(h(b, j), hr[j], 1e-5);
    }
  }
}

TEST(Layers, SequenceEncoderMatchesScalarUGRU) {
  std::mt19937 rng(6);
  const int c = 8, in = 6, steps = 5, batch = 3;
  SequenceEncoder enc;
  enc.conv.weight = random_matrix(c, in * 3, rng, 0.5f);
  enc.conv.bias = random_row(c, rng, 0.2f);
  enc.conv.in_channels = in;
  GRU bwd = random_gru(c, c, rng);
  GRU fwd = random_gru(c, 2 * c, rng);
  enc.ugru = UGRU::from(bwd, fwd);
  RowMatrixXf x = random_matrix(batch, steps * in, rng);
  SequenceScratch s;
  s.reserve(steps, batch, in, c);
  RowMatrixXf out(batch, c);
  enc.apply(x, steps, s, out);
  for (int b = 0; b < batch; ++b) {
    // conv + relu
    std::vector<std::vector<double>> xs(steps, std::vector<double>(c));
    for (int t = 0; t < steps; ++t)
      for (int o = 0; o < c; ++o) {
        double v = enc.conv.bias(o);
        for (int i = 0; i < in; ++i)
          for (int k = 0; k < 3; ++k) {
            int tt = t + k - 1;
            if (tt >= 0 && tt < steps) v += double(enc.conv.weight(o, i * 3 + k)) * x(b, tt * in + i);
          }
        xs[t][o] = std::max(0.0, v);
      }
    // backward GRU: b_t is the state after reading x_t, going from x_T down
    std::vector<std::vector<double>> bs(steps);
    std::vector<double> h(c, 0.0);
    for (int t = steps - 1; t >= 0; --t) bs[t] = h = ref_gru_step(enc.ugru.bwd, xs[t], h);
    std::fill(h.begin(), h.end(), 0.0);
    for (int t = 0; t < steps; ++t) {
      std::vector<double> cat = xs[t];
      cat.insert(cat.end(), bs[t].begin(), bs[t].end());
      h = ref_gru_step(enc.ugru.fwd, cat, h);
    }
    for (int j = 0; j < c; ++j) EXPECT_NEAR(out(b, j), h[j], 1e-5);
  }
}

namespace {
MultiHeadAttention random_attention(int c, int heads, std::mt19937& rng) {
  MultiHeadAttention a;
  a.q = random_linear(c, c, rng);
  a.k = random_linear(c, c, rng);
  a.v = random_linear(c, c, rng);
  a.out = random_linear(c, c, rng);
  a.norm = random_norm(c, rng);
  a.num_heads = heads;
  return a;
}

// ReLU(LN(xq + (softmax(Q K^T / sqrt(d)) V per head) Wout^T + bout)), over valid keys only.
Dmat ref_attention(const MultiHeadAttention& a, const RowMatrixXf& xq, const RowMatrixXf& xkv,
                   const std::vector<uint8_t>& valid) {
  const int c = a.q.out(), d = c / a.num_heads, nq = xq.rows(), nk = xkv.rows();
  auto row = [](const RowMatrixXf& m, int i) {
    return std::vector<double>(m.row(i).data(), m.row(i).data() + m.cols());
  };
  Dmat Q(nq), K(nk), V(nk), out(nq);
  for (int i = 0; i < nq; ++i) Q[i] = ref_linear(row(xq, i), a.q.weight, &a.q.bias);
  for (int j = 0; j < nk; ++j) {
    K[j] = ref_linear(row(xkv, j), a.k.weight, &a.k.bias);
    V[j] = ref_linear(row(xkv, j), a.v.weight, &a.v.bias);
  }
  for (int i = 0; i < nq; ++i) {
    std::vector<double> cat(c, 0.0);
    for (int h = 0; h < a.num_heads; ++h) {
      std::vector<double> w(nk, 0.0);
      double top = -1e300, sum = 0;
      for (int j = 0; j < nk; ++j) {
        if (!valid[j]) continue;
        double s = 0;
        for (int e = 0; e < d; ++e) s += Q[i][h * d + e] * K[j][h * d + e];
        w[j] = s / std::sqrt(double(d));
        top = std::max(top, w[j]);
      }
      for (int j = 0; j < nk; ++j) sum += valid[j] ? (w[j] = std::exp(w[j] - top)) : (w[j] = 0);
      for (int j = 0; j < nk; ++j)
        for (int e = 0; e < d; ++e) cat[h * d + e] += w[j] / sum * V[j][h * d + e];
    }
    auto o = ref_linear(cat, a.out.weight, &a.out.bias);
    for (int e = 0; e < c; ++e) o[e] += xq(i, e);
    out[i] = ref_layernorm(o, a.norm);
    for (double& v : out[i]) v = std::max(0.0, v);
  }
  return out;
}
}  // namespace

TEST(Layers, AttentionMatchesScalarAndIgnoresMaskedKeys) {
  std::mt19937 rng(7);
  const int c = 16, heads = 4, nq = 3, nk = 7;
  MultiHeadAttention a = random_attention(c, heads, rng);
  RowMatrixXf xq = random_matrix(nq, c, rng), xkv = random_matrix(nk, c, rng);
  AttentionScratch s;
  s.reserve(nq, nk, c);
  RowMatrixXf y(nq, c);

  std::vector<uint8_t> all(nk, 1);
  a.apply(xq, xkv, nullptr, y, s);
  Dmat ref = ref_attention(a, xq, xkv, all);
  for (int i = 0; i < nq; ++i)
    for (int e = 0; e < c; ++e) EXPECT_NEAR(y(i, e), ref[i][e], 1e-4);

  std::vector<uint8_t> mask = {1, 0, 1, 1, 0, 0, 1};
  a.apply(xq, xkv, mask.data(), y, s);
  Dmat ref_masked = ref_attention(a, xq, xkv, mask);
  for (int i = 0; i < nq; ++i)
    for (int e = 0; e < c; ++e) EXPECT_NEAR(y(i, e), ref_masked[i][e], 1e-4);
  // The masked keys' values must not matter.
  RowMatrixXf other = xkv, y2(nq, c);
  for (int j : {1, 4, 5}) other.row(j) = random_matrix(1, c, rng, 50.0f);
  a.apply(xq, other, mask.data(), y2, s);
  EXPECT_EQ((y - y2).cwiseAbs().maxCoeff(), 0.0f);
  // ... while the mask itself does change the result.
  RowMatrixXf y_all(nq, c);
  a.apply(xq, xkv, nullptr, y_all, s);
  EXPECT_GT((y - y_all).cwiseAbs().maxCoeff(), 1e-3f);
}

TEST(Layers, SelfAttentionInPlace) {
  std::mt19937 rng(8);
  const int c = 16, n = 5;
  MultiHeadAttention a = random_attention(c, 4, rng);
  RowMatrixXf x = random_matrix(n, c, rng), y(n, c);
  AttentionScratch s;
  s.reserve(n, n, c);
  a.apply(x, x, nullptr, y, s);
  a.apply(x, x, nullptr, x, s);  // y aliases xq and xkv
  EXPECT_LT((x - y).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(Layers, AttentionWithNoValidKeyGivesOutputBias) {
  std::mt19937 rng(9);
  const int c = 8;
  MultiHeadAttention a = random_attention(c, 2, rng);
  RowMatrixXf xq = random_matrix(2, c, rng), xkv = random_matrix(3, c, rng), y(2, c);
  AttentionScratch s;
  s.reserve(2, 3, c);
  std::vector<uint8_t> none(3, 0);
  a.apply(xq, xkv, none.data(), y, s);
  for (int i = 0; i < 2; ++i) {
    std::vector<double> o(c);
    for (int e = 0; e < c; ++e) o[e] = xq(i, e) + a.out.bias(e);
    auto ref = ref_layernorm(o, a.norm);
    for (int e = 0; e < c; ++e) EXPECT_NEAR(y(i, e), std::max(0.0, ref[e]), 1e-5);
  }
}

// Both paths: the hand-assembled layer (one product over five dense blocks) and the packed one
// (left and right only over the nodes that have such a neighbour), against a dense adjacency.
TEST(Layers, GraphConvMatchesDenseAdjacency) {
  std::mt19937 rng(10);
  const int c = 8, n = 7;
  Linear self = random_linear(c, c, rng);
  std::array<RowMatrixXf, 4> wr;
  for (auto& w : wr) w = random_matrix(c, c, rng, 0.3f);
  GraphConv hand;
  hand.weight.resize(c, 5 * c);
  hand.weight.leftCols(c) = self.weight;
  for (int r = 0; r < 4; ++r) hand.weight.middleCols((r + 1) * c, c) = wr[r];
  hand.bias = self.bias;
  hand.norm = random_norm(c, rng);
  GraphConv packed = hand;
  packed.pack();

  std::vector<RelationLists> cases(3);
  cases[0][kPred] = {{1, 0}, {2, 1}, {3, 1}, {3, 1}};  // duplicate pair counts twice
  cases[0][kSucc] = {{0, 1}, {1, 2}, {1, 3}};
  cases[0][kLeft] = {{4, 5}, {6, 5}, {4, 6}};  // node 4 twice: one row of sums
  cases[0][kRight] = {{5, 4}, {0, 4}};
  cases[1][kPred] = {{1, 0}};  // no side neighbours at all
  for (int i = 0; i < n; ++i) {  // every node has both side neighbours
    cases[2][kLeft].push_back({i, (i + 1) % n});
    cases[2][kRight].push_back({(i + 1) % n, i});
  }
  for (size_t k = 0; k < cases.size(); ++k) {
    const RelationLists& rel = cases[k];
    RowMatrixXf f = random_matrix(n, c, rng);
    // Dense: pre = F Ws^T + b + sum_r A_r F W_r^T, A_r[dst][src] = number of pairs.
    RowMatrixXf pre = (f * self.weight.transpose()).rowwise() + self.bias;
    for (int r = 0; r < 4; ++r) {
      Eigen::MatrixXf adj = Eigen::MatrixXf::Zero(n, n);
      for (auto [dst, src] : rel[r]) adj(dst, src) += 1;
      pre += adj * f * wr[r].transpose();
    }
    for (const GraphConv* g : {&hand, &packed}) {
      SCOPED_TRACE(std::string(g == &hand ? "hand-assembled" : "packed") + ", case " + std::to_string(k));
      RowMatrixXf x = f, y(n, c);
      GraphScratch s;
      s.reserve(n, c);
      g->apply(x, rel, y, s);
      for (int i = 0; i < n; ++i) {
        auto ref = ref_layernorm(std::vector<double>(pre.row(i).data(), pre.row(i).data() + c), g->norm);
        for (int e = 0; e < c; ++e) EXPECT_NEAR(y(i, e), std::max(0.0, ref[e]), 1e-4);
      }
      g->apply(x, rel, y, s);  // the scratch is clean for the next call
      g->apply(x, rel, x, s);  // in place
      EXPECT_LT((x - y).cwiseAbs().maxCoeff(), 1e-6f);
    }
  }

  for (const GraphConv* g : {&hand, &packed}) {
    RelationLists rel = cases[0];
    rel[kLeft].push_back({2, 7});
    RowMatrixXf y = random_matrix(n, c, rng);
    GraphScratch s;
    s.reserve(n, c);
    try {
      g->apply(y, rel, y, s);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("left"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("(2, 7)"), std::string::npos) << e.what();
    }
  }
}

TEST(Layers, ParamsCheckSizeAndName) {
  TensorMap t;
  t["a.weight"] = Tensor{{2, 3}, {1, 2, 3, 4, 5, 6}};
  RowMatrixXf m = matrix_param(t, "a.weight", 2, 3);
  EXPECT_EQ(m(1, 0), 4.0f);
  EXPECT_THROW(matrix_param(t, "a.weight", 3, 3), WeightsError);
  try {
    matrix_param(t, "b.weight", 2, 3);
    FAIL();
  } catch (const WeightsError& e) {
    EXPECT_NE(std::string(e.what()).find("b.weight"), std::string::npos);
  }
}

// The packed product kernel against double-precision loops: odd sizes (not multiples of the
// panel width or the row block), bias, accumulate, relu, and a strided output block.
TEST(Layers, GemmPackedMatchesScalarLoops) {
  std::mt19937 rng(11);
  for (const auto& [m, k, n] : {std::array<int, 3>{1, 1, 1}, {7, 5, 3}, {37, 64, 192},
                                 {130, 129, 17}, {24, 128, 64}}) {
    const RowMatrixXf a = random_matrix(m, k, rng), w = random_matrix(n, k, rng);
    const RowVectorXf b = random_row(n, rng);
    const PackedMatrix packed(w);
    ASSERT_EQ(packed.rows(), n);
    ASSERT_EQ(packed.depth(), k);
    RowMatrixXf big = random_matrix(m, n + 5, rng);   // y is a block of a wider matrix
    const RowMatrixXf before = big;
    gemm_packed(a, packed, b.data(), big.block(0, 2, m, n));
    RowMatrixXf acc = before;
    gemm_packed(a, packed, nullptr, acc.block(0, 2, m, n), /*accumulate=*/true);
    RowMatrixXf rel(m, n);
    gemm_packed(a, packed, b.data(), rel, false, /*relu=*/true);
    double worst = 0;
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int q = 0; q < k; ++q) s += double(a(i, q)) * w(j, q);
        worst = std::max(worst, std::abs(s + b(j) - big(i, j + 2)));
        worst = std::max(worst, std::abs(s + before(i, j + 2) - acc(i, j + 2)));
        worst = std::max(worst, std::abs(std::max(0.0, s + b(j)) - rel(i, j)));
      }
      // Columns outside the block are untouched.
      EXPECT_EQ(big(i, 0), before(i, 0));
      EXPECT_EQ(big(i, 1), before(i, 1));
      for (int j = n + 2; j < n + 5; ++j) EXPECT_EQ(big(i, j), before(i, j));
    }
    EXPECT_LT(worst, 1e-3) << m << "x" << k << "x" << n;
  }
}
