// The AVX-512 kernel (16 floats per panel). Built with -mavx512f -mavx512dq -mfma for this file
// only; called only where the CPU has them (gemm.cpp).
#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/softmax.hpp"
#include "gohome/kernels/gemm.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

namespace {
struct Simd {
  using V = __m512;
  static constexpr int kWidth = 16;
  static constexpr int kAccumulators = 24;  // of 32 zmm registers
  static V zero() { return _mm512_setzero_ps(); }
  static V set1(float x) { return _mm512_set1_ps(x); }
  static V load(const float* p) { return _mm512_load_ps(p); }
  static V fma(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
  static V max(V a, V b) { return _mm512_max_ps(a, b); }
  static __mmask16 mask(int n) { return static_cast<__mmask16>((1u << n) - 1); }
  static V load_cols(const float* p, int n) {
    return n == kWidth ? _mm512_loadu_ps(p) : _mm512_maskz_loadu_ps(mask(n), p);
  }
  static void store_cols(float* p, V v, int n) {
    if (n == kWidth) _mm512_storeu_ps(p, v);
    else _mm512_mask_storeu_ps(p, mask(n), v);
  }
};
}  // namespace

#define GOHOME_GEMM_ENTRY gemm_avx512
#include "gemm_tile.inc"

#define GOHOME_GATES_WIDTH 16
#define GOHOME_GATES_ENTRY gru_gates_avx512
#include "gates.inc"

#define GOHOME_CELL_HEAD_ENTRY cell_head_avx512
#include "cell_head.inc"

#define GOHOME_SOFTMAX_ENTRY softmax_rows_avx512
#include "softmax.inc"

#else
#include "gohome/errors.hpp"
void gohome::kernels::gemm_avx512(const GemmArgs&) {
  throw ConfigError("gemm_avx512: not built for this architecture");
}
void gohome::kernels::gru_gates_avx512(const GruGatesArgs&) {
  throw ConfigError("gru_gates_avx512: not built for this architecture");
}
void gohome::kernels::cell_head_avx512(const CellHeadArgs&) {
  throw ConfigError("cell_head_avx512: not built for this architecture");
}
void gohome::kernels::softmax_rows_avx512(const SoftmaxArgs&) {
  throw ConfigError("softmax_rows_avx512: not built for this architecture");
}
#endif
