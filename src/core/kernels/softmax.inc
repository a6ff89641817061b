// The row-softmax kernel (kernels/softmax.hpp), written once over the compiler's vector extension
// and compiled once per instruction set by the file that includes it, after gates.inc (its VF,
// loads, stores and vexp). Internal linkage only, for the reason given in gemm_tile.inc.
//
// The including file defines GOHOME_SOFTMAX_ENTRY (the entry's name) before including this.
namespace {

// One row: [0, full) in vectors, the rest through a zero-padded copy whose padding is kept out of
// the maximum (-inf) and of the sum (masked after the exp).
void softmax_row_dense(float* x, std::ptrdiff_t n, float scale) {
  const std::ptrdiff_t full = n / kGw * kGw, rest = n - full;
  const float neg_inf = -__builtin_inff();
  float tail[kGw];
  for (int l = 0; l < kGw; ++l) tail[l] = l < rest ? x[full + l] * scale : neg_inf;
  VF top = gate_load(tail);
  for (std::ptrdiff_t j = 0; j < full; j += kGw) {
    const VF v = gate_load(x + j) * scale;
    gate_store(x + j, v);
    top = v > top ? v : top;
  }
  float m = neg_inf;
  for (int l = 0; l < kGw; ++l) m = top[l] > m ? top[l] : m;
  VF sum = splat(0.0f);
  for (std::ptrdiff_t j = 0; j < full; j += kGw) {
    const VF e = vexp(gate_load(x + j) - m);
    gate_store(x + j, e);
    sum += e;
  }
  for (int l = 0; l < kGw; ++l) tail[l] = l < rest ? tail[l] - m : -100.0f;
  VF e_tail = vexp(gate_load(tail));
  for (int l = rest; l < kGw; ++l) e_tail[l] = 0.0f;
  sum += e_tail;
  float s = 0.0f;
  for (int l = 0; l < kGw; ++l) s += sum[l];
  const float inv = s > 0.0f ? 1.0f / s : 0.0f;
  for (std::ptrdiff_t j = 0; j < full; j += kGw) gate_store(x + j, gate_load(x + j) * inv);
  for (std::ptrdiff_t l = 0; l < rest; ++l) x[full + l] = e_tail[l] * inv;
}

// A row with a key mask (not on the hot path): one float at a time through the same exp.
void softmax_row_masked(float* x, std::ptrdiff_t n, float scale, const uint8_t* valid) {
  float m = -__builtin_inff();
  for (std::ptrdiff_t j = 0; j < n; ++j) {
    x[j] *= scale;
    if (valid[j] && x[j] > m) m = x[j];
  }
  float s = 0.0f;
  for (std::ptrdiff_t j = 0; j < n; ++j) {
    x[j] = valid[j] ? vexp(splat(x[j] - m))[0] : 0.0f;
    s += x[j];
  }
  const float inv = s > 0.0f ? 1.0f / s : 0.0f;
  for (std::ptrdiff_t j = 0; j < n; ++j) x[j] *= inv;
}

}  // namespace

namespace gohome::kernels {

void GOHOME_SOFTMAX_ENTRY(const SoftmaxArgs& a) {
  for (std::ptrdiff_t r = 0; r < a.rows; ++r) {
    float* row = a.x + r * a.stride;
    if (a.valid) softmax_row_masked(row, a.cols, a.scale, a.valid);
    else softmax_row_dense(row, a.cols, a.scale);
  }
}

}  // namespace gohome::kernels
