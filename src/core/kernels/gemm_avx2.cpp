// The AVX2+FMA kernel (8 floats per panel). Built with -mavx2 -mfma for this file only; called
// only where the CPU has both (gemm.cpp).
#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/softmax.hpp"
#include "gohome/kernels/gemm.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

namespace {
struct Simd {
  using V = __m256;
  static constexpr int kWidth = 8;
  static constexpr int kAccumulators = 12;  // of 16 ymm registers
  static V zero() { return _mm256_setzero_ps(); }
  static V set1(float x) { return _mm256_set1_ps(x); }
  static V load(const float* p) { return _mm256_load_ps(p); }
  static V fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
  static V max(V a, V b) { return _mm256_max_ps(a, b); }
  static __m256i mask(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static V load_cols(const float* p, int n) {
    return n == kWidth ? _mm256_loadu_ps(p) : _mm256_maskload_ps(p, mask(n));
  }
  static void store_cols(float* p, V v, int n) {
    if (n == kWidth) _mm256_storeu_ps(p, v);
    else _mm256_maskstore_ps(p, mask(n), v);
  }
};
}  // namespace

#define GOHOME_GEMM_ENTRY gemm_avx2
#include "gemm_tile.inc"

#define GOHOME_GATES_WIDTH 8
#define GOHOME_GATES_ENTRY gru_gates_avx2
#include "gates.inc"

#define GOHOME_CELL_HEAD_ENTRY cell_head_avx2
#include "cell_head.inc"

#define GOHOME_SOFTMAX_ENTRY softmax_rows_avx2
#include "softmax.inc"

#else
#include "gohome/errors.hpp"
void gohome::kernels::gemm_avx2(const GemmArgs&) {
  throw ConfigError("gemm_avx2: not built for this architecture");
}
void gohome::kernels::gru_gates_avx2(const GruGatesArgs&) {
  throw ConfigError("gru_gates_avx2: not built for this architecture");
}
void gohome::kernels::cell_head_avx2(const CellHeadArgs&) {
  throw ConfigError("cell_head_avx2: not built for this architecture");
}
void gohome::kernels::softmax_rows_avx2(const SoftmaxArgs&) {
  throw ConfigError("softmax_rows_avx2: not built for this architecture");
}
#endif
