#pragma once
// The GRU cell's gates (sigmoid, tanh and the state update), one kernel per instruction set like
// the products (gemm.hpp): the rest of the core is compiled for baseline x86-64, where the
// transcendental functions of the gates run 4 floats at a time.
#include <cstddef>

namespace gohome::kernels {

// One GRU cell update (torch's GRUCell, gate order r, z, n) for `rows` rows. Per row, gi and gh
// hold the r, z, n pre-activations in 3 * channels consecutive floats (gh with b_hh added; gh is
// used as scratch and left changed). h (rows, channels) is updated in place:
//   r = sigmoid(gi_r + gh_r), z = sigmoid(gi_z + gh_z), n = tanh(gi_n + r gh_n), h = n + z (h - n).
struct GruGatesArgs {
  const float* gi;
  std::ptrdiff_t gi_stride;
  float* gh;
  std::ptrdiff_t gh_stride;
  float* h;
  std::ptrdiff_t h_stride;
  std::ptrdiff_t rows;
  int channels;
};

// With the active kernel (gemm.hpp's active_isa()).
void gru_gates(const GruGatesArgs& args);

// The kernels themselves, for tests: each needs its ISA (cpu_supports). sigmoid and tanh come
// from one exp (Cephes' polynomial, about 1 ulp); results agree with std::tanh and 1/(1+exp(-x))
// to about 2e-7 absolute on every path.
void gru_gates_generic(const GruGatesArgs& args);
void gru_gates_avx2(const GruGatesArgs& args);
void gru_gates_avx512(const GruGatesArgs& args);

}  // namespace gohome::kernels
