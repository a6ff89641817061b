// The register-tiled product kernel, written once over a SIMD traits type and compiled once per
// instruction set (gemm_generic.cpp, gemm_avx2.cpp, gemm_avx512.cpp, each with its own flags).
// Everything here has internal linkage and uses no inline function of a shared header, so code
// compiled for AVX-512 can never be picked by the linker for a caller on another path.
//
// The including file defines, before including this:
//   struct Simd { using V; kWidth; kAccumulators; zero(); set1(x); load(p) (aligned); fma(a, b, c)
//                 = a*b + c; max(a, b); load_cols(p, n); store_cols(p, v, n) (first n floats) };
//   GOHOME_GEMM_ENTRY: the name of the entry function (gemm_generic, ...).
namespace {

using Index = std::ptrdiff_t;
constexpr int kMaxPanelsPerKernel = 4;
constexpr int imin(int a, int b) { return a < b ? a : b; }
constexpr int imax(int a, int b) { return a > b ? a : b; }
constexpr Index lmin(Index a, Index b) { return a < b ? a : b; }
// Rows per register tile: the accumulators are shared by NP panels, at most 14 rows.
constexpr int rows_for(int np) { return imin(14, imax(1, Simd::kAccumulators / np)); }
// Rows in blocks that keep the block of a (and of y) in L1 while each group of panels is reused.
constexpr Index kRowBlock = 48;

// Rows [r0, min(r0 + MR, r_end)) x panels [p0, p0 + NP) of y. Rows past r_end (the end of the
// row block) would repeat the last row (computed, not stored): they belong to the next block, and
// storing them here would add an accumulating product twice. panel_group gives the rows after the
// last full tile a tile of their own height, so this is a guard.
// Only the last panel of y may be partial.
template <int MR, int NP>
__attribute__((noinline)) void micro_kernel(const gohome::kernels::GemmArgs& g, Index r0, Index r_end, int p0) {
  using V = typename Simd::V;
  constexpr int W = Simd::kWidth;
  const Index valid = lmin(MR, r_end - r0);
  const float* arow[MR];
  for (int r = 0; r < MR; ++r) arow[r] = g.a + (r0 + lmin(r, valid - 1)) * g.lda;
  const int c0 = p0 * W;
  int cols[NP];  // valid columns per panel
  for (int p = 0; p < NP; ++p) cols[p] = imax(0, imin(W, g.n - c0 - p * W));
  V acc[MR][NP];
  if (g.accumulate) {
    for (int r = 0; r < MR; ++r) {
      const float* yr = g.y + (r0 + lmin(r, valid - 1)) * g.ldy + c0;
      for (int p = 0; p < NP; ++p) acc[r][p] = Simd::load_cols(yr + p * W, cols[p]);
    }
  } else {
    V init[NP];
    for (int p = 0; p < NP; ++p)
      init[p] = g.bias ? Simd::load_cols(g.bias + c0 + p * W, cols[p]) : Simd::zero();
    for (int r = 0; r < MR; ++r)
      for (int p = 0; p < NP; ++p) acc[r][p] = init[p];
  }
  const float* w0 = g.w + static_cast<Index>(p0) * g.k * W;
  const Index panel_stride = static_cast<Index>(g.k) * W;
  for (int j = 0; j < g.k; ++j) {
    V b[NP];
    for (int p = 0; p < NP; ++p) b[p] = Simd::load(w0 + p * panel_stride + j * W);
    for (int r = 0; r < MR; ++r) {
      const V x = Simd::set1(arow[r][j]);
      for (int p = 0; p < NP; ++p) acc[r][p] = Simd::fma(x, b[p], acc[r][p]);
    }
  }
  if (g.relu) {
    const V zero = Simd::zero();
    for (int r = 0; r < MR; ++r)
      for (int p = 0; p < NP; ++p) acc[r][p] = Simd::max(acc[r][p], zero);
  }
  for (int r = 0; r < MR; ++r) {
    if (r >= valid) break;
    float* yr = g.y + (r0 + r) * g.ldy + c0;
    for (int p = 0; p < NP; ++p) Simd::store_cols(yr + p * W, acc[r][p], cols[p]);
  }
}

// The rows left after the full tiles of a block, in a tile of exactly that height (R = rows): a
// short batch (the ~10 agents of a target, the attention queries) then computes no repeated rows.
template <int NP, int R>
void tail_tile(const gohome::kernels::GemmArgs& g, Index r0, Index r_end, int p0, int rows) {
  if constexpr (R >= 1) {
    if (rows == R)
      micro_kernel<R, NP>(g, r0, r_end, p0);
    else
      tail_tile<NP, R - 1>(g, r0, r_end, p0, rows);
  }
}

template <int NP>
void panel_group(const gohome::kernels::GemmArgs& g, Index r_begin, Index r_end, int p0) {
  constexpr int MR = rows_for(NP);
  Index r0 = r_begin;
  for (; r0 + MR <= r_end; r0 += MR) micro_kernel<MR, NP>(g, r0, r_end, p0);
  if (r0 < r_end) tail_tile<NP, MR - 1>(g, r0, r_end, p0, static_cast<int>(r_end - r0));
}

}  // namespace

namespace gohome::kernels {

void GOHOME_GEMM_ENTRY(const GemmArgs& g) {
  const int panels = g.panels;
  for (Index r0 = 0; r0 < g.m; r0 += kRowBlock) {
    const Index r1 = lmin(g.m, r0 + kRowBlock);
    for (int p0 = 0; p0 < panels;) {
      const int np = imin(kMaxPanelsPerKernel, panels - p0);
      switch (np) {
        case 4: panel_group<4>(g, r0, r1, p0); break;
        case 3: panel_group<3>(g, r0, r1, p0); break;
        case 2: panel_group<2>(g, r0, r1, p0); break;
        default: panel_group<1>(g, r0, r1, p0); break;
      }
      p0 += np;
    }
  }
}

}  // namespace gohome::kernels
