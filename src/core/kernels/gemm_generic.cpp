// The portable kernel: 4-float vectors of the compiler's vector extension (SSE2 on x86-64,
// NEON on ARM), built with the baseline flags only.
#include <cstring>

#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/softmax.hpp"
#include "gohome/kernels/gemm.hpp"

namespace {
struct Simd {
  typedef float V __attribute__((vector_size(16)));
  static constexpr int kWidth = 4;
  static constexpr int kAccumulators = 12;
  static V zero() { return V{0, 0, 0, 0}; }
  static V set1(float x) { return V{x, x, x, x}; }
  static V load(const float* p) { return *reinterpret_cast<const V*>(p); }
  static V fma(V a, V b, V c) { return a * b + c; }
  static V max(V a, V b) { return a > b ? a : b; }
  static V load_cols(const float* p, int n) {
    V v = zero();
    std::memcpy(&v, p, sizeof(float) * n);
    return v;
  }
  static void store_cols(float* p, V v, int n) { std::memcpy(p, &v, sizeof(float) * n); }
};
}  // namespace

#define GOHOME_GEMM_ENTRY gemm_generic
#include "gemm_tile.inc"

#define GOHOME_GATES_WIDTH 4
#define GOHOME_GATES_ENTRY gru_gates_generic
#include "gates.inc"

#define GOHOME_CELL_HEAD_ENTRY cell_head_generic
#include "cell_head.inc"

#define GOHOME_SOFTMAX_ENTRY softmax_rows_generic
#include "softmax.inc"
