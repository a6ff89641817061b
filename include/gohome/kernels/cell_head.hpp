#pragma once
// The heatmap's cell head (docs/architecture.md, "Forward", step 12) as one kernel per
// instruction set, like the products (gemm.hpp) and the GRU gates (gates.hpp):
//   prob_i = sigmoid(w_out . ReLU(W_h [feats_i, image[slot_i], geom_i] + b_h) + b_out)
// for every raster cell i. The cell's input row is read from where its three parts already are
// (the cell's R_features, its pixel's I2 row, its geometry) and the hidden layer stays in
// registers: no (cells, 2Rc+6) input or (cells, hidden) hidden matrix is written or read back,
// and the one-output layer and the sigmoid need no pass of their own.
#include <cstddef>
#include <cstdint>
#include <memory>

namespace gohome::kernels {

// W_h (hidden, in) row-major, b_h (hidden), w_out (hidden), b_out, repacked once for the
// kernel of one panel width: W_h^T with the hidden units padded with zeros to a whole number of
// vectors, then b_h and w_out padded alike, 64-byte aligned.
class CellHeadWeights {
 public:
  // The kernels keep up to this many vectors of hidden units per cell in registers.
  static constexpr int kMaxVectors = 4;
  CellHeadWeights() = default;
  // width: the panel width of the kernel that will read it (0: the active kernel's).
  CellHeadWeights(const float* w_hidden, const float* b_hidden, const float* w_out, float b_out,
                  int hidden, int in, int width = 0);
  // Whether a kernel can run it: packed, and hidden fits kMaxVectors vectors of `width`.
  static bool fits(int hidden, int width) { return hidden >= 1 && hidden <= kMaxVectors * width; }
  bool empty() const { return !storage_; }
  int hidden() const { return hidden_; }
  int hidden_padded() const { return padded_; }
  int in() const { return in_; }
  int width() const { return width_; }
  float b_out() const { return b_out_; }
  const float* data() const { return storage_.get(); }  // in rows of W_h^T, then b_h, then w_out

 private:
  int hidden_ = 0, padded_ = 0, in_ = 0, width_ = 0;
  float b_out_ = 0.0f;
  std::shared_ptr<const float> storage_;
};

// Plain data only (see GemmArgs). The input of cell i is [feats row i (feat_dim), image row
// slot[i] (feat_dim; zeros where slot[i] < 0), geom row i (geom_dim)], in that order, so
// in = 2 feat_dim + geom_dim.
struct CellHeadArgs {
  const float* feats;
  std::ptrdiff_t feats_stride;
  const float* geom;
  std::ptrdiff_t geom_stride;
  const int32_t* slot;
  const float* image;
  std::ptrdiff_t image_stride;
  const float* weights;  // CellHeadWeights::data(), packed for the kernel's width
  int hidden_padded;
  float b_out;
  float* prob;  // (n) written
  std::ptrdiff_t n;
  int feat_dim;
  int geom_dim;
};
// The widest feat_dim the kernels read from an image row of zeros.
constexpr int kCellHeadMaxFeatDim = 64;

// With the active kernel; ConfigError if the weights were packed for another width or do not fit.
void cell_head(const CellHeadWeights& w, const CellHeadArgs& args);

// The kernels themselves, for tests: each needs its ISA (cpu_supports) and weights packed for its
// width. Hidden sums in input order with fused multiply-adds where the ISA has them, as the product
// kernels do; the output sum and the sigmoid (gates.hpp's exp) to about 2e-7.
void cell_head_generic(const CellHeadArgs& args);
void cell_head_avx2(const CellHeadArgs& args);
void cell_head_avx512(const CellHeadArgs& args);

}  // namespace gohome::kernels
