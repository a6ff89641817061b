#pragma once
// The attention's row softmax as one kernel per instruction set, like the GRU gates (gates.hpp),
// whose vectorised exp it shares: the rest of the core calls the C library's expf one float at a
// time, which was about a third of an attention layer.
#include <cstddef>
#include <cstdint>

namespace gohome::kernels {

// For each of `rows` rows of `cols` floats (row r at x + r * stride), in place:
//   x <- softmax(scale * x) over the entries whose valid[j] != 0 (valid == nullptr: all), 0 for
//   the others; a row without a valid entry becomes all zeros.
struct SoftmaxArgs {
  float* x;
  std::ptrdiff_t stride;
  std::ptrdiff_t rows;
  std::ptrdiff_t cols;
  float scale;
  const uint8_t* valid;
};

// With the active kernel (gemm.hpp's active_isa()).
void softmax_rows(const SoftmaxArgs& args);

// The kernels themselves, for tests: each needs its ISA (cpu_supports). Agree with the softmax in
// double precision to about 1e-7 relative.
void softmax_rows_generic(const SoftmaxArgs& args);
void softmax_rows_avx2(const SoftmaxArgs& args);
void softmax_rows_avx512(const SoftmaxArgs& args);

}  // namespace gohome::kernels
