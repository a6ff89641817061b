// The GRU gate kernel (kernels/gates.hpp), written once over the compiler's vector extension and
// compiled once per instruction set by the file that includes it (gemm_generic.cpp,
// gemm_avx2.cpp, gemm_avx512.cpp, each with its own flags). Internal linkage only and no inline
// function of a shared header, for the reason given in gemm_tile.inc.
//
// The including file defines GOHOME_GATES_WIDTH (floats per vector) and GOHOME_GATES_ENTRY (the
// entry's name) before including this.
namespace {

constexpr int kGw = GOHOME_GATES_WIDTH;
typedef float VF __attribute__((vector_size(kGw * 4)));
typedef int VI __attribute__((vector_size(kGw * 4)));

inline VF gate_load(const float* p) {
  VF v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void gate_store(float* p, VF v) { __builtin_memcpy(p, &v, sizeof v); }
inline VF splat(float x) { return VF{} + x; }

// exp with Cody-Waite range reduction and Cephes' degree-6 polynomial; x is clamped to
// [-87.3, 88], inside which 2^n stays a normal float (n in [-126, 127]).
inline VF vexp(VF x) {
  x = x > splat(88.0f) ? splat(88.0f) : x;
  x = x < splat(-87.3f) ? splat(-87.3f) : x;
  const VF t = x * 1.44269504088896341f;
  const VI n = __builtin_convertvector(t + (t >= splat(0.0f) ? splat(0.5f) : splat(-0.5f)), VI);
  const VF nf = __builtin_convertvector(n, VF);
  VF r = x - nf * 0.693359375f;
  r = r - nf * -2.12194440e-4f;
  VF p = splat(1.9875691500e-4f);
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const VF y = p * (r * r) + r + 1.0f;
  const VI bits = (n + 127) << 23;
  return y * (VF)bits;  // the bits of 2^n
}
inline VF vsigmoid(VF x) { return 1.0f / (1.0f + vexp(-x)); }
inline VF vtanh(VF x) { return 1.0f - 2.0f / (1.0f + vexp(x + x)); }

inline void gate_block(const float* gi, const float* gh, float* h, int c, int j) {
  const VF r = vsigmoid(gate_load(gi + j) + gate_load(gh + j));
  const VF z = vsigmoid(gate_load(gi + c + j) + gate_load(gh + c + j));
  const VF n = vtanh(gate_load(gi + 2 * c + j) + r * gate_load(gh + 2 * c + j));
  const VF hv = gate_load(h + j);
  gate_store(h + j, n + z * (hv - n));
}

}  // namespace

namespace gohome::kernels {

void GOHOME_GATES_ENTRY(const GruGatesArgs& a) {
  const int c = a.channels;
  for (std::ptrdiff_t b = 0; b < a.rows; ++b) {
    const float* gi = a.gi + b * a.gi_stride;
    const float* gh = a.gh + b * a.gh_stride;
    float* h = a.h + b * a.h_stride;
    int j = 0;
    for (; j + kGw <= c; j += kGw) gate_block(gi, gh, h, c, j);
    if (j < c) {  // the last partial vector, through zero-padded copies
      const int rest = c - j;
      float ti[3 * kGw] = {}, th[3 * kGw] = {}, hh[kGw] = {};
      for (int g = 0; g < 3; ++g)
        for (int i = 0; i < rest; ++i) {
          ti[g * kGw + i] = gi[g * c + j + i];
          th[g * kGw + i] = gh[g * c + j + i];
        }
      for (int i = 0; i < rest; ++i) hh[i] = h[j + i];
      gate_block(ti, th, hh, kGw, 0);
      for (int i = 0; i < rest; ++i) h[j + i] = hh[i];
    }
  }
}

}  // namespace gohome::kernels
