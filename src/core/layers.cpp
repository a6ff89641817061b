#include "gohome/layers.hpp"

#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/softmax.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gohome/errors.hpp"
#include "gohome/lane_graph.hpp"  // Relation

namespace gohome::nn {

using Eigen::Index;

namespace {

// Eigen packs GEMM operands into buffers of at most (depth x rows) and (depth x cols) floats;
// below this size they live on the stack, above it on the heap.
constexpr Index kStackFloats = EIGEN_STACK_ALLOCATION_LIMIT / sizeof(float);

Index chunk_for_depth(Index depth) {
  Index c = std::max<Index>(1, kStackFloats / std::max<Index>(1, depth));
  if (c >= 32) c -= c % 16;  // keep whole register tiles
  return c;
}
// Row blocks of at most 256: measured faster than larger ones here (the block of y stays in L2).
Index row_chunk_for_depth(Index depth) { return std::min<Index>(256, chunk_for_depth(depth)); }

// y = a b (+= if accumulate); a (m, k), b (k, n).
template <typename A, typename B, typename Y>
void matmul_nn(const A& a, const B& b, Y&& y) {
  const Index m = a.rows(), k = a.cols(), n = b.cols();
  if (m == 0 || n == 0) return;
  if (k == 0) {
    y.setZero();
    return;
  }
  const Index step = chunk_for_depth(k);
  for (Index c0 = 0; c0 < n; c0 += step) {
    const Index nc = std::min(step, n - c0);
    for (Index r0 = 0; r0 < m; r0 += step) {
      const Index mr = std::min(step, m - r0);
      y.block(r0, c0, mr, nc).noalias() = a.middleRows(r0, mr) * b.middleCols(c0, nc);
    }
  }
}

const Tensor& find_tensor(const TensorMap& t, const std::string& name) {
  auto it = t.find(name);
  if (it == t.end()) throw WeightsError("weights: tensor '" + name + "' is missing");
  return it->second;
}

}  // namespace

namespace {
// y = init + a w^T block by block; init: 0 = zero, 1 = keep y, 2 = bias row. Initialising each
// block just before its product keeps it in cache (Eigen's own `=` would memset all of y first).
void product_nt(ConstMat a, ConstMat w, OutMat y, int init, const RowVectorXf* bias) {
  const Index m = a.rows(), k = a.cols(), n = w.rows();
  eigen_assert(w.cols() == k && y.rows() == m && y.cols() == n);
  if (m == 0 || n == 0) return;
  const Index step = chunk_for_depth(k), row_step = row_chunk_for_depth(k);
  for (Index c0 = 0; c0 < n; c0 += step) {
    const Index nc = std::min(step, n - c0);
    for (Index r0 = 0; r0 < m; r0 += row_step) {
      const Index mr = std::min(row_step, m - r0);
      auto yb = y.block(r0, c0, mr, nc);
      if (init == 0) yb.setZero();
      if (init == 2) yb.rowwise() = bias->segment(c0, nc);
      if (k > 0) yb.noalias() += a.middleRows(r0, mr) * w.middleRows(c0, nc).transpose();
    }
  }
}
}  // namespace

void matmul_nt(ConstMat a, ConstMat w, OutMat y, bool accumulate) {
  product_nt(a, w, y, accumulate ? 1 : 0, nullptr);
}

void linear_nt(ConstMat a, ConstMat w, const RowVectorXf& bias, OutMat y) {
  product_nt(a, w, y, 2, &bias);
}

void gemm_packed(ConstMat a, const PackedMatrix& w, const float* bias, OutMat y, bool accumulate,
                 bool relu) {
  eigen_assert(a.cols() == w.depth() && y.rows() == a.rows() && y.cols() == w.rows());
  kernels::gemm(a.data(), a.outerStride(), a.rows(), w, bias, y.data(), y.outerStride(), accumulate,
                relu);
}

void relu(OutMat x) { x = x.cwiseMax(0.0f); }

void sigmoid(OutMat x) { x = x.array().logistic().matrix(); }

RowMatrixXf matrix_param(const TensorMap& t, const std::string& name, int rows, int cols) {
  const Tensor& tensor = find_tensor(t, name);
  if (static_cast<int64_t>(tensor.data.size()) != static_cast<int64_t>(rows) * cols)
    throw WeightsError("weights: tensor '" + name + "' has " + std::to_string(tensor.data.size()) +
                       " values, expected " + std::to_string(static_cast<int64_t>(rows) * cols));
  return Eigen::Map<const RowMatrixXf>(tensor.data.data(), rows, cols);
}

RowVectorXf vector_param(const TensorMap& t, const std::string& name, int size) {
  return matrix_param(t, name, 1, size);
}

// ---- Linear ----------------------------------------------------------------------------------
Linear Linear::load(const TensorMap& t, const std::string& prefix, int out, int in,
                    bool with_bias, bool pack) {
  Linear l;
  l.weight = matrix_param(t, prefix + ".weight", out, in);
  if (with_bias) l.bias = vector_param(t, prefix + ".bias", out);
  if (pack) l.pack();
  return l;
}

void Linear::pack() {
  if (out() > 1) packed = PackedMatrix(weight);
}

void Linear::apply(ConstMat x, OutMat y, bool relu_after) const {
  if (is_packed()) {
    gemm_packed(x, packed, bias.size() > 0 ? bias.data() : nullptr, y, false, relu_after);
    return;
  }
  if (bias.size() > 0)
    linear_nt(x, weight, bias, y);
  else
    matmul_nt(x, weight, y);
  if (relu_after) relu(y);
}

// ---- LayerNorm -------------------------------------------------------------------------------
LayerNorm LayerNorm::load(const TensorMap& t, const std::string& prefix, int channels) {
  LayerNorm n;
  n.weight = vector_param(t, prefix + ".weight", channels);
  n.bias = vector_param(t, prefix + ".bias", channels);
  return n;
}

void LayerNorm::apply(OutMat x) const {
  const float inv_n = 1.0f / static_cast<float>(x.cols());
  for (Index i = 0; i < x.rows(); ++i) {
    auto row = x.row(i).array();
    const float mean = row.sum() * inv_n;
    const float var = (row - mean).square().sum() * inv_n;
    const float rstd = 1.0f / std::sqrt(var + eps);
    row = (row - mean) * rstd * weight.array() + bias.array();
  }
}

// ---- Conv1d ----------------------------------------------------------------------------------
Conv1dReLU Conv1dReLU::load(const TensorMap& t, const std::string& prefix, int out, int in) {
  Conv1dReLU c;
  c.weight = matrix_param(t, prefix + ".weight", out, in * 3);
  c.bias = vector_param(t, prefix + ".bias", out);
  c.in_channels = in;
  c.packed = PackedMatrix(c.weight);
  return c;
}

void Conv1dReLU::apply(ConstMat x, int steps, OutMat y, OutMat cols) const {
  const Index batch = x.rows(), in = in_channels;
  eigen_assert(x.cols() == steps * in && y.rows() == steps * batch && cols.cols() == in * 3);
  for (int t = 0; t < steps; ++t) {
    for (Index b = 0; b < batch; ++b) {
      float* dst = &cols(t * batch + b, 0);
      const float* src = x.data() + b * x.outerStride();
      for (int k = 0; k < 3; ++k) {
        const int tt = t + k - 1;
        const bool inside = tt >= 0 && tt < steps;
        for (Index i = 0; i < in; ++i) dst[i * 3 + k] = inside ? src[tt * in + i] : 0.0f;
      }
    }
  }
  if (packed.rows() == weight.rows() && packed.depth() == weight.cols()) {
    gemm_packed(cols.topRows(steps * batch), packed, bias.data(), y, false, /*relu=*/true);
  } else {
    linear_nt(cols.topRows(steps * batch), weight, bias, y);
    relu(y);
  }
}

// ---- GRU -------------------------------------------------------------------------------------
GRU GRU::load(const TensorMap& t, const std::string& prefix, int hidden, int in) {
  GRU g;
  g.weight_ih = matrix_param(t, prefix + ".weight_ih", 3 * hidden, in);
  g.weight_hh = matrix_param(t, prefix + ".weight_hh", 3 * hidden, hidden);
  g.bias_ih = vector_param(t, prefix + ".bias_ih", 3 * hidden);
  g.bias_hh = vector_param(t, prefix + ".bias_hh", 3 * hidden);
  return g;
}

void GRU::input_projection(ConstMat x, OutMat gi) const { linear_nt(x, weight_ih, bias_ih, gi); }

namespace {
// One GRU cell update for `batch` rows: gi, gh hold the r, z, n pre-activations (gh with
// b_hh added) in 3C consecutive columns at the given strides; h (batch, C) is updated in place.
// The kernel of this CPU's instruction set (kernels/gates.hpp).
void gru_gates(const float* gi, Index gi_stride, float* gh, Index gh_stride, OutMat h) {
  kernels::gru_gates({gi, gi_stride, gh, gh_stride, h.data(), h.outerStride(), h.rows(),
                      static_cast<int>(h.cols())});
}
}  // namespace

void GRU::step(ConstMat gi, OutMat h, OutMat gh, bool h_is_zero) const {
  if (h_is_zero) {
    h.setZero();
    gh.rowwise() = bias_hh;
  } else {
    linear_nt(h, weight_hh, bias_hh, gh);
  }
  gru_gates(gi.data(), gi.outerStride(), gh.data(), gh.outerStride(), h);
}

void GRU::run(ConstMat gi, int steps, int batch, bool reverse, OutMat h, OutMat gh,
              OutMat* states) const {
  for (int s = 0; s < steps; ++s) {
    const int t = reverse ? steps - 1 - s : s;
    step(gi.middleRows(static_cast<Index>(t) * batch, batch), h, gh, s == 0);
    if (states) states->middleRows(static_cast<Index>(t) * batch, batch) = h;
  }
}

void UGRUScratch::reserve(int steps, int max_batch, int channels) {
  const Index block = std::min(max_batch, UGRU::kBatchBlock);
  if (gi.rows() < static_cast<Index>(steps) * block || gi.cols() != 6 * channels)
    gi.resize(static_cast<Index>(steps) * block, 6 * channels);
  if (gh.rows() < block || gh.cols() != 6 * channels) gh.resize(block, 6 * channels);
}

UGRU UGRU::from(GRU bwd, GRU fwd) {
  UGRU u;
  const Index c = bwd.hidden();
  u.w_x.resize(6 * c, c);
  u.w_x << bwd.weight_ih, fwd.weight_ih.leftCols(c);
  u.w_h.resize(6 * c, c);
  u.w_h << bwd.weight_hh, fwd.weight_ih.rightCols(c);
  u.b_x.resize(6 * c);
  u.b_x << bwd.bias_ih, fwd.bias_ih;
  u.b_h = RowVectorXf::Zero(6 * c);
  u.b_h.head(3 * c) = bwd.bias_hh;
  u.packed_x = PackedMatrix(u.w_x);
  u.packed_bwd_hh = PackedMatrix(bwd.weight_hh);
  u.packed_fwd_b = PackedMatrix(u.w_h.bottomRows(3 * c));
  u.packed_fwd_hh = PackedMatrix(fwd.weight_hh);
  u.bwd = std::move(bwd);
  u.fwd = std::move(fwd);
  return u;
}

UGRU UGRU::load(const TensorMap& t, const std::string& prefix, int channels) {
  return from(GRU::load(t, prefix + ".bwd", channels, channels),
              GRU::load(t, prefix + ".fwd", channels, 2 * channels));
}

void UGRU::apply(ConstMat x, int steps, int batch, UGRUScratch& s, OutMat out) const {
  const Index c = channels();
  if (batch == 0) return;
  for (Index b0 = 0; b0 < batch; b0 += kBatchBlock) {
    const Index nb = std::min<Index>(kBatchBlock, batch - b0);
    // Block rows t*nb + i: [:, 0:3C] backward, [:, 3C:6C] forward input projections.
    auto gi = s.gi.topRows(static_cast<Index>(steps) * nb);
    auto gh = s.gh.topLeftCorner(nb, 3 * c);
    auto gi_bwd = [&](int t) { return gi.block(static_cast<Index>(t) * nb, 0, nb, 3 * c); };
    auto gi_fwd = [&](int t) { return gi.block(static_cast<Index>(t) * nb, 3 * c, nb, 3 * c); };
    for (int t = 0; t < steps; ++t)
      gemm_packed(x.middleRows(static_cast<Index>(t) * batch + b0, nb), packed_x, b_x.data(),
                  gi.middleRows(static_cast<Index>(t) * nb, nb));
    // Backward pass. The state before step t is b_{t+1}: its product with the forward GRU's
    // b-half of W_ih completes the forward input projection of step t+1.
    OutMat h = out.middleRows(b0, nb);
    for (int t = steps - 1; t >= 0; --t) {
      if (t == steps - 1) {
        h.setZero();
        gh.rowwise() = bwd.bias_hh;
      } else {
        gemm_packed(h, packed_bwd_hh, bwd.bias_hh.data(), gh);
        gemm_packed(h, packed_fwd_b, nullptr, gi_fwd(t + 1), /*accumulate=*/true);
      }
      auto gib = gi_bwd(t);
      gru_gates(gib.data(), gib.outerStride(), gh.data(), gh.outerStride(), h);
    }
    gemm_packed(h, packed_fwd_b, nullptr, gi_fwd(0), /*accumulate=*/true);
    // Forward pass over the completed input projections.
    for (int t = 0; t < steps; ++t) {
      if (t == 0) {
        h.setZero();
        gh.rowwise() = fwd.bias_hh;
      } else {
        gemm_packed(h, packed_fwd_hh, fwd.bias_hh.data(), gh);
      }
      auto gif = gi_fwd(t);
      gru_gates(gif.data(), gif.outerStride(), gh.data(), gh.outerStride(), h);
    }
  }
}

void SequenceScratch::reserve(int steps, int max_batch, int in, int channels) {
  const Index rows = static_cast<Index>(steps) * max_batch;
  if (seq.rows() < rows || seq.cols() != channels) seq.resize(rows, channels);
  if (cols.rows() < rows || cols.cols() != 3 * in) cols.resize(rows, 3 * in);
  ugru.reserve(steps, max_batch, channels);
}

SequenceEncoder SequenceEncoder::load(const TensorMap& t, const std::string& prefix, int in,
                                      int channels) {
  SequenceEncoder e;
  e.conv = Conv1dReLU::load(t, prefix + ".conv", channels, in);
  e.ugru = UGRU::load(t, prefix + ".ugru", channels);
  return e;
}

void SequenceEncoder::apply(ConstMat x, int steps, SequenceScratch& s, OutMat out) const {
  const Index rows = static_cast<Index>(steps) * x.rows();
  if (x.rows() == 0) return;
  auto seq = s.seq.topRows(rows);
  conv.apply(x, steps, seq, s.cols.topRows(rows));
  ugru.apply(seq, steps, static_cast<int>(x.rows()), s.ugru, out);
}

// ---- attention -------------------------------------------------------------------------------
void AttentionScratch::reserve(int max_q, int max_kv, int channels) {
  auto fit = [](RowMatrixXf& m, Index r, Index c) {
    if (m.rows() < r || m.cols() < c) m.resize(std::max(r, m.rows()), std::max(c, m.cols()));
  };
  fit(q, max_q, channels);
  fit(k, max_kv, channels);
  fit(v, max_kv, channels);
  fit(kt, channels, max_kv);
  fit(scores, max_q, max_kv);
  fit(heads, max_q, channels);
  fit(proj, max_q, channels);
}

MultiHeadAttention MultiHeadAttention::load(const TensorMap& t, const std::string& prefix,
                                            int channels, int heads) {
  MultiHeadAttention a;
  a.q = Linear::load(t, prefix + ".q", channels, channels);
  a.k = Linear::load(t, prefix + ".k", channels, channels);
  a.v = Linear::load(t, prefix + ".v", channels, channels);
  a.out = Linear::load(t, prefix + ".out", channels, channels);
  a.norm = LayerNorm::load(t, prefix + ".norm", channels);
  a.num_heads = heads;
  return a;
}

namespace {
// Heads up to this width take the loops of apply() below; wider ones Eigen's products.
constexpr Index kMaxLoopHeadDim = 64;
// y[0, n) = a x[0, n) and y[0, n) += a x[0, n): plain loops the compiler vectorises (restrict:
// the rows never overlap).
inline void scaled_copy(float* __restrict y, const float* __restrict x, float a, Index n) {
  for (Index j = 0; j < n; ++j) y[j] = a * x[j];
}
inline void add_scaled(float* __restrict y, const float* __restrict x, float a, Index n) {
  for (Index j = 0; j < n; ++j) y[j] += a * x[j];
}
}  // namespace

void MultiHeadAttention::apply(ConstMat xq, ConstMat xkv, const uint8_t* key_valid, OutMat y,
                               AttentionScratch& s) const {
  const Index nq = xq.rows(), nk = xkv.rows(), c = q.out(), d = c / num_heads;
  if (nq == 0) return;
  auto Q = s.q.topLeftCorner(nq, c);
  auto K = s.k.topLeftCorner(nk, c);
  auto V = s.v.topLeftCorner(nk, c);
  auto heads = s.heads.topLeftCorner(nq, c);
  q.apply(xq, Q);
  k.apply(xkv, K);
  v.apply(xkv, V);
  const float scale = 1.0f / std::sqrt(static_cast<float>(d));
  // Per head, plain loops over the few queries instead of two Eigen products (each packs its
  // operands, which costs more than the products at these sizes): the scores of a query as d
  // passes over the keys of K^T, its output as a sum over the keys in four independent chains.
  const bool loops = d <= kMaxLoopHeadDim;
  auto KT = s.kt.topLeftCorner(c, nk);
  if (loops) KT = K.transpose();
  for (Index h = 0; h < num_heads; ++h) {
    auto S = s.scores.topLeftCorner(nq, nk);
    if (loops) {
      for (Index i = 0; i < nq; ++i) {
        const float* qi = &Q(i, h * d);
        float* row = &S(i, 0);
        scaled_copy(row, &KT(h * d, 0), qi[0], nk);
        for (Index t = 1; t < d; ++t) add_scaled(row, &KT(h * d + t, 0), qi[t], nk);
      }
    } else {
      matmul_nt(Q.middleCols(h * d, d), K.middleCols(h * d, d), S);
    }
    kernels::softmax_rows({S.data(), S.outerStride(), nq, nk, scale, key_valid});
    if (!loops) {
      matmul_nn(S, V.middleCols(h * d, d), heads.middleCols(h * d, d));
      continue;
    }
    for (Index i = 0; i < nq; ++i) {
      const float* p = &S(i, 0);
      float acc[4][kMaxLoopHeadDim];
      for (auto& a : acc) std::fill_n(a, d, 0.0f);
      Index j = 0;
      for (; j + 4 <= nk; j += 4)
        for (int u = 0; u < 4; ++u) add_scaled(acc[u], &V(j + u, h * d), p[j + u], d);
      for (; j < nk; ++j) add_scaled(acc[0], &V(j, h * d), p[j], d);
      float* out = &heads(i, h * d);
      for (Index t = 0; t < d; ++t) out[t] = (acc[0][t] + acc[1][t]) + (acc[2][t] + acc[3][t]);
    }
  }
  auto proj = s.proj.topLeftCorner(nq, c);
  out.apply(heads, proj);
  y = xq + proj;
  norm.apply(y);
  relu(y);
}

// ---- graph convolution -----------------------------------------------------------------------
void GraphScratch::reserve(int max_nodes, int channels) {
  if (agg.rows() < max_nodes || agg.cols() != (1 + kNumRelations) * channels)
    agg.resize(max_nodes, (1 + kNumRelations) * channels);
  if (side.rows() < max_nodes || side.cols() != channels) side.resize(max_nodes, channels);
  if (slot.size() < static_cast<size_t>(max_nodes)) slot.assign(static_cast<size_t>(max_nodes), -1);
  for (auto& nodes : side_nodes) nodes.reserve(static_cast<size_t>(max_nodes));
}

GraphConv GraphConv::load(const TensorMap& t, const std::string& prefix, int channels) {
  GraphConv g;
  g.weight.resize(channels, (1 + kNumRelations) * channels);
  g.weight.leftCols(channels) = matrix_param(t, prefix + ".self.weight", channels, channels);
  for (int r = 0; r < kNumRelations; ++r)
    g.weight.middleCols((1 + r) * channels, channels) =
        matrix_param(t, prefix + "." + kRelationNames[r] + ".weight", channels, channels);
  g.bias = vector_param(t, prefix + ".self.bias", channels);
  g.norm = LayerNorm::load(t, prefix + ".norm", channels);
  g.pack();
  return g;
}

void GraphConv::pack() {
  const Index c = weight.rows();
  packed_dense = PackedMatrix(weight.leftCols(3 * c));
  packed_side[0] = PackedMatrix(weight.middleCols(3 * c, c));
  packed_side[1] = PackedMatrix(weight.rightCols(c));
}

void GraphConv::apply(ConstMat f, const RelationLists& relations, OutMat y,
                      GraphScratch& s) const {
  const Index n = f.rows(), c = f.cols();
  if (n == 0) return;
  for (int r = 0; r < kNumRelations; ++r)
    for (const auto& [dst, src] : relations[r])
      if (dst < 0 || dst >= n || src < 0 || src >= n)
        throw InputError(std::string("graph relation '") + kRelationNames[r] + "': pair (" +
                         std::to_string(dst) + ", " + std::to_string(src) +
                         ") outside the " + std::to_string(n) + " lanes");
  auto agg = s.agg.topRows(n);
  agg.leftCols(c) = f;
  // Block 1 + r of row dst: the sum of f over dst's sources in relation r.
  const auto gather_dense = [&](int r) {
    for (const auto& [dst, src] : relations[r]) agg.block(dst, (1 + r) * c, 1, c) += f.row(src);
  };
  const bool packed = packed_dense.rows() == weight.rows() && packed_dense.depth() == 3 * c;
  if (!packed) {  // hand-assembled layer: all five blocks dense, one product
    agg.rightCols(kNumRelations * c).setZero();
    for (int r = 0; r < kNumRelations; ++r) gather_dense(r);
    linear_nt(agg, weight, bias, y);
    norm.apply(y);
    relu(y);
    return;
  }
  // Every sum is gathered before y is written (y may alias f).
  agg.middleCols(c, 2 * c).setZero();
  gather_dense(kPred);
  gather_dense(kSucc);
  for (int side = 0; side < 2; ++side) {
    auto& nodes = s.side_nodes[side];
    nodes.clear();
    const Index col = (3 + side) * c;
    for (const auto& [dst, src] : relations[kLeft + side]) {
      int& row = s.slot[static_cast<size_t>(dst)];
      if (row < 0) {
        row = static_cast<int>(nodes.size());
        nodes.push_back(dst);
        agg.block(row, col, 1, c).setZero();
      }
      agg.block(row, col, 1, c) += f.row(src);
    }
    for (int node : nodes) s.slot[static_cast<size_t>(node)] = -1;
  }
  gemm_packed(agg.leftCols(3 * c), packed_dense, bias.data(), y);
  for (int side = 0; side < 2; ++side) {
    const auto& nodes = s.side_nodes[side];
    const Index m = static_cast<Index>(nodes.size());
    if (m == 0) continue;
    auto prod = s.side.topRows(m);
    gemm_packed(agg.block(0, (3 + side) * c, m, c), packed_side[side], nullptr, prod);
    for (Index i = 0; i < m; ++i) y.row(nodes[static_cast<size_t>(i)]) += prod.row(i);
  }
  norm.apply(y);
  relu(y);
}

}  // namespace gohome::nn
