#pragma once
// Building blocks of the GOHOME network (docs/architecture.md, "Layers") on preallocated
// row-major float buffers. apply() functions write into storage the caller owns and never
// allocate; scratch structs are sized once by reserve().
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/featurizer.hpp"  // RowMatrixXf
#include "gohome/kernels/gemm.hpp"
#include "gohome/weights.hpp"

namespace gohome::nn {

using ConstMat = Eigen::Ref<const RowMatrixXf>;
using OutMat = Eigen::Ref<RowMatrixXf>;
using RowVectorXf = Eigen::RowVectorXf;
using TensorMap = std::map<std::string, Tensor>;
using RelationLists = std::array<std::vector<std::pair<int, int>>, kNumRelations>;  // (dst, src)

// y = a w^T (y += a w^T if accumulate); a (m, k), w (n, k), y (m, n). The product is split so
// that Eigen's packing buffers fit its stack limit: the product never touches the heap.
void matmul_nt(ConstMat a, ConstMat w, OutMat y, bool accumulate = false);
// y = bias + a w^T (bias broadcast over rows), in one pass.
void linear_nt(ConstMat a, ConstMat w, const RowVectorXf& bias, OutMat y);
void relu(OutMat x);     // in place
void sigmoid(OutMat x);  // in place

// A weight matrix repacked once for the product kernel (kernels/gemm.hpp), from an Eigen block.
class PackedMatrix : public kernels::PackedMatrix {
 public:
  PackedMatrix() = default;
  explicit PackedMatrix(ConstMat w)
      : kernels::PackedMatrix(w.data(), static_cast<int>(w.rows()), static_cast<int>(w.cols()),
                              w.outerStride()) {}
};

// y = bias + a W^T (bias: w.rows() values, or nullptr for none), or y += a W^T when accumulate;
// relu clamps the result at 0. a (m, k) and y (m, n) row-major with any row stride. Same sums
// as matmul_nt in depth order; never allocates. Runs the CPU's kernel (kernels::active_isa).
void gemm_packed(ConstMat a, const PackedMatrix& w, const float* bias, OutMat y,
                 bool accumulate = false, bool relu = false);

// A weight tensor as a matrix (rows, cols) or vector; WeightsError names the tensor if it is
// absent or its element count differs.
RowMatrixXf matrix_param(const TensorMap& t, const std::string& name, int rows, int cols);
RowVectorXf vector_param(const TensorMap& t, const std::string& name, int size);

// torch nn.Linear: y = x W^T + b.
struct Linear {
  RowMatrixXf weight;  // (out, in)
  RowVectorXf bias;    // (out); empty for a layer without bias
  // weight packed by pack() (load() calls it unless told not to); a layer assembled by hand and
  // not packed, or of one output, takes the plain Eigen product.
  PackedMatrix packed;
  // pack = false: for a layer whose weight is only read directly (never through apply), so that
  // no packed copy is built that nothing reads.
  static Linear load(const TensorMap& t, const std::string& prefix, int out, int in,
                     bool with_bias = true, bool pack = true);
  void pack();  // for out > 1: one output is a matrix-vector product, which Eigen does unpadded
  int in() const { return static_cast<int>(weight.cols()); }
  int out() const { return static_cast<int>(weight.rows()); }
  bool is_packed() const { return packed.rows() == weight.rows() && packed.depth() == weight.cols(); }
  // y (x.rows(), out); relu clamps the result at 0 in the same pass.
  void apply(ConstMat x, OutMat y, bool relu = false) const;
};

// LayerNorm over the columns of each row (biased variance, as torch), in place.
struct LayerNorm {
  RowVectorXf weight, bias;
  float eps = 1e-5f;
  static LayerNorm load(const TensorMap& t, const std::string& prefix, int channels);
  void apply(OutMat x) const;
};

// Conv1d(in, out, kernel 3, padding 1) over each sequence of a batch, then ReLU.
struct Conv1dReLU {
  RowMatrixXf weight;  // (out, in*3): torch (out, in, 3) flattened; column i*3+k reads x[t+k-1][i]
  RowVectorXf bias;    // (out)
  int in_channels = 0;
  // weight packed by load(); a layer assembled by hand (empty) takes the plain Eigen product.
  PackedMatrix packed;
  static Conv1dReLU load(const TensorMap& t, const std::string& prefix, int out, int in);
  int out() const { return static_cast<int>(weight.rows()); }
  // x (batch, steps*in): sequence b in row b, step-major. y (steps*batch, out) time-major:
  // row t*batch + b. cols (steps*batch, in*3): im2col scratch.
  void apply(ConstMat x, int steps, OutMat y, OutMat cols) const;
};

// torch nn.GRUCell, gate order r, z, n; h_0 = 0.
struct GRU {
  RowMatrixXf weight_ih, weight_hh;  // (3C, in), (3C, C)
  RowVectorXf bias_ih, bias_hh;      // (3C)
  static GRU load(const TensorMap& t, const std::string& prefix, int hidden, int in);
  int hidden() const { return static_cast<int>(weight_hh.cols()); }
  // gi = x W_ih^T + b_ih for many rows at once (the part of the cell that does not need h).
  void input_projection(ConstMat x, OutMat gi) const;
  // One step for a batch: h (batch, C) is replaced by h'. gh (batch, 3C) scratch.
  // h_is_zero skips the hidden product (first step).
  void step(ConstMat gi, OutMat h, OutMat gh, bool h_is_zero) const;
  // Over time-major sequences: gi (steps*batch, 3C), row t*batch + b. reverse reads the last
  // step first. h (batch, C) ends as the final state; states, if given, (steps*batch, C)
  // receives the state after reading step t in row t*batch + b.
  void run(ConstMat gi, int steps, int batch, bool reverse, OutMat h, OutMat gh,
           OutMat* states = nullptr) const;
};

struct UGRUScratch {
  RowMatrixXf gi;  // (steps*block, 6C): backward then forward input projections of a block
  RowMatrixXf gh;  // (block, 6C); block = min(max_batch, UGRU::kBatchBlock)
  void reserve(int steps, int max_batch, int channels);
};

// UGRU: backward GRU giving b_t, forward GRU over [x_t, b_t]; the encoding is the last
// forward state. The forward GRU's input product is split, [x_t, b_t] W_ih^T =
// x_t W_ih[:, :C]^T + b_t W_ih[:, C:]^T, and each half is fused with a backward product of the
// same left operand (N = 6C instead of 3C): same arithmetic, fewer and wider GEMMs, and the
// b_t are never stored.
//
// apply() runs the sequences in blocks of kBatchBlock rows, each through all steps (rows never
// interact): the block's projections stay in cache and each GRU gate update follows its
// product while the rows are in L1. The products use the packed copies built by from().
struct UGRU {
  static constexpr int kBatchBlock = 24;
  GRU bwd, fwd;
  RowMatrixXf w_x, w_h;  // (6C, C): [bwd.W_ih; fwd.W_ih[:, :C]], [bwd.W_hh; fwd.W_ih[:, C:]]
  RowVectorXf b_x;       // (6C): [bwd.b_ih, fwd.b_ih]
  RowVectorXf b_h;       // (6C): [bwd.b_hh, 0]
  PackedMatrix packed_x;       // w_x
  PackedMatrix packed_bwd_hh;  // bwd.W_hh
  PackedMatrix packed_fwd_b;   // fwd.W_ih[:, C:] (the b_t half of the forward input)
  PackedMatrix packed_fwd_hh;  // fwd.W_hh
  static UGRU from(GRU bwd, GRU fwd);  // builds the fused and packed matrices
  static UGRU load(const TensorMap& t, const std::string& prefix, int channels);
  int channels() const { return bwd.hidden(); }
  // x (steps*batch, C) time-major (row t*batch + b). out (batch, C).
  void apply(ConstMat x, int steps, int batch, UGRUScratch& s, OutMat out) const;
};

struct SequenceScratch {
  RowMatrixXf seq;   // (steps*batch, C) conv output, time-major
  RowMatrixXf cols;  // (steps*batch, in*3)
  UGRUScratch ugru;
  void reserve(int steps, int max_batch, int in, int channels);
};

// LaneEncoder / TrajEncoder: Conv1d + ReLU, then UGRU over the steps.
struct SequenceEncoder {
  Conv1dReLU conv;
  UGRU ugru;
  static SequenceEncoder load(const TensorMap& t, const std::string& prefix, int in, int channels);
  // x (batch, steps*in) -> out (batch, C).
  void apply(ConstMat x, int steps, SequenceScratch& s, OutMat out) const;
};

struct AttentionScratch {
  RowMatrixXf q, k, v;  // (max_q, C), (max_kv, C), (max_kv, C)
  RowMatrixXf kt;       // (C, max_kv) K transposed
  RowMatrixXf scores;   // (max_q, max_kv)
  RowMatrixXf heads;    // (max_q, C) concatenated head outputs
  RowMatrixXf proj;     // (max_q, C) output projection
  void reserve(int max_q, int max_kv, int channels);
};

// Multi-head attention with residual: y = ReLU(LN(xq + MHA(xq, xkv))). Key j is ignored where
// key_valid[j] == 0 (nullptr: all valid). A query with no valid key gets zero attention
// weights, so its MHA output is the output bias. y may alias xq (self-attention in place).
struct MultiHeadAttention {
  Linear q, k, v, out;
  LayerNorm norm;
  int num_heads = 1;
  static MultiHeadAttention load(const TensorMap& t, const std::string& prefix, int channels,
                                 int heads);
  void apply(ConstMat xq, ConstMat xkv, const uint8_t* key_valid, OutMat y,
             AttentionScratch& s) const;
};

struct GraphScratch {
  RowMatrixXf agg;   // (max_nodes, 5C): [F, sum pred, sum succ, left sums, right sums]
  RowMatrixXf side;  // (max_nodes, C): the product of one side relation's sums
  std::vector<int> slot;  // (max_nodes) a node's row among the current side relation's sums, -1 none
  std::array<std::vector<int>, 2> side_nodes;  // left, right: the node of each row of sums
  void reserve(int max_nodes, int channels);
};

// Lane-graph convolution: y = ReLU(LN(f W_self^T + b + sum_r scatter_add_dst(f[src] W_r^T))).
// Computed as [f, A_pred f, A_succ f] [W_self W_pred W_succ]^T (one product over every node), plus
// A_r f W_r^T for left and right over only the nodes that have such a neighbour (about a quarter
// of the lanes on INTERACTION maps), added to their rows. y may alias f. InputError if a pair is
// out of range.
struct GraphConv {
  RowMatrixXf weight;  // (C, 5C): self, pred, succ, left, right side by side
  RowVectorXf bias;    // (C) self.bias
  LayerNorm norm;
  // From pack() (load() calls it): [self pred succ] and left, right. A layer assembled by hand and
  // not packed takes the plain Eigen product over all five blocks.
  PackedMatrix packed_dense;
  std::array<PackedMatrix, 2> packed_side;
  static GraphConv load(const TensorMap& t, const std::string& prefix, int channels);
  void pack();
  void apply(ConstMat f, const RelationLists& relations, OutMat y, GraphScratch& s) const;
};

}  // namespace gohome::nn
