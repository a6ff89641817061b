// The cell-head kernel (kernels/cell_head.hpp), written once over the compiler's vector extension
// and compiled once per instruction set by the file that includes it, after gates.inc: it uses
// that file's vector type VF (kGw floats), loads, stores and vsigmoid. Internal linkage only, for
// the reason given in gemm_tile.inc.
//
// The including file defines GOHOME_CELL_HEAD_ENTRY (the entry's name) before including this.
namespace {

// A broadcast: x - 0 is x for every float, so the compiler drops the subtraction (gates.inc's
// splat, 0 + x, is not the identity for -0 and costs a scalar add per call on a runtime value).
inline VF broadcast(float x) { return x - VF{}; }

// NV vectors of hidden units per cell; CB cells at a time share each weight vector loaded, so that
// CB * NV independent accumulator chains hide the latency of the fused multiply-adds.
template <int NV>
void cell_head_tile(const gohome::kernels::CellHeadArgs& a) {
  constexpr int CB = NV >= 8 ? 1 : 8 / NV;
  const int fd = a.feat_dim, gd = a.geom_dim, hp = a.hidden_padded;
  const int in = 2 * fd + gd;
  const float* wt = a.weights;         // (in, hp)
  const float* bh = wt + static_cast<std::ptrdiff_t>(in) * hp;
  const float* wo = bh + hp;
  float zeros[gohome::kernels::kCellHeadMaxFeatDim] = {};
  VF w_out[NV], b_hid[NV];
  for (int v = 0; v < NV; ++v) {
    w_out[v] = gate_load(wo + v * kGw);
    b_hid[v] = gate_load(bh + v * kGw);
  }
  for (std::ptrdiff_t i0 = 0; i0 < a.n; i0 += CB) {
    const int nb = static_cast<int>(a.n - i0 < CB ? a.n - i0 : CB);
    const float* feat[CB];
    const float* img[CB];
    const float* geo[CB];
    for (int b = 0; b < CB; ++b) {
      const std::ptrdiff_t i = i0 + (b < nb ? b : nb - 1);  // a short last block repeats its last cell
      feat[b] = a.feats + i * a.feats_stride;
      geo[b] = a.geom + i * a.geom_stride;
      img[b] = a.slot[i] < 0 ? zeros : a.image + static_cast<std::ptrdiff_t>(a.slot[i]) * a.image_stride;
    }
    VF acc[CB][NV];
    for (int b = 0; b < CB; ++b)
      for (int v = 0; v < NV; ++v) acc[b][v] = b_hid[v];
    const auto rows = [&](const float* const* src, int count, const float* w) {
      for (int j = 0; j < count; ++j) {
        VF wj[NV];
        for (int v = 0; v < NV; ++v) wj[v] = gate_load(w + static_cast<std::ptrdiff_t>(j) * hp + v * kGw);
        for (int b = 0; b < CB; ++b) {
          const VF x = broadcast(src[b][j]);
          for (int v = 0; v < NV; ++v) acc[b][v] = x * wj[v] + acc[b][v];
        }
      }
    };
    rows(feat, fd, wt);
    rows(img, fd, wt + static_cast<std::ptrdiff_t>(fd) * hp);
    rows(geo, gd, wt + static_cast<std::ptrdiff_t>(2 * fd) * hp);
    for (int b = 0; b < nb; ++b) {
      VF t = splat(0.0f);
      for (int v = 0; v < NV; ++v) {
        const VF h = acc[b][v] > splat(0.0f) ? acc[b][v] : splat(0.0f);
        t = h * w_out[v] + t;
      }
      float z = a.b_out;
      for (int l = 0; l < kGw; ++l) z += t[l];
      a.prob[i0 + b] = z;
    }
  }
  // The sigmoid over the whole output, kGw cells at a time.
  std::ptrdiff_t i = 0;
  for (; i + kGw <= a.n; i += kGw) gate_store(a.prob + i, vsigmoid(gate_load(a.prob + i)));
  if (i < a.n) {
    float tail[kGw] = {};
    const std::ptrdiff_t rest = a.n - i;
    for (std::ptrdiff_t l = 0; l < rest; ++l) tail[l] = a.prob[i + l];
    gate_store(tail, vsigmoid(gate_load(tail)));
    for (std::ptrdiff_t l = 0; l < rest; ++l) a.prob[i + l] = tail[l];
  }
}

}  // namespace

namespace gohome::kernels {

void GOHOME_CELL_HEAD_ENTRY(const CellHeadArgs& a) {
  if (a.n <= 0) return;
  switch (a.hidden_padded / kGw) {
    case 1: cell_head_tile<1>(a); break;
    case 2: cell_head_tile<2>(a); break;
    case 3: cell_head_tile<3>(a); break;
    default: cell_head_tile<4>(a); break;  // cell_head() lets no more than kMaxVectors through
  }
}

}  // namespace gohome::kernels
