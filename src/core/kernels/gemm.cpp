// Kernel choice and weight packing. The choice is made once: PackedMatrix layouts depend on it.
#include "gohome/kernels/gemm.hpp"
#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gates.hpp"
#include "gohome/kernels/softmax.hpp"

#include <cstdlib>
#include <algorithm>
#include <new>
#include <string>

#include "gohome/errors.hpp"

namespace gohome::kernels {

namespace {

int width_of(Isa isa) {
  switch (isa) {
    case Isa::Avx512: return 16;
    case Isa::Avx2Fma: return 8;
    default: return 4;
  }
}

Isa choose_isa() {
  const char* forced = std::getenv("GOHOME_KERNEL");
  if (forced && *forced) {
    const std::string f(forced);
    Isa isa;
    if (f == "generic") isa = Isa::Generic;
    else if (f == "avx2") isa = Isa::Avx2Fma;
    else if (f == "avx512") isa = Isa::Avx512;
    else throw ConfigError("GOHOME_KERNEL=" + f + ": expected generic, avx2 or avx512");
    if (!cpu_supports(isa))
      throw ConfigError("GOHOME_KERNEL=" + f + ": this CPU lacks the instructions of that kernel");
    return isa;
  }
  if (cpu_supports(Isa::Avx512)) return Isa::Avx512;
  if (cpu_supports(Isa::Avx2Fma)) return Isa::Avx2Fma;
  return Isa::Generic;
}

}  // namespace

bool cpu_supports(Isa isa) {
#if defined(__x86_64__) || defined(__i386__)
  switch (isa) {
    case Isa::Avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("fma");
    case Isa::Avx2Fma:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    default:
      return true;
  }
#else
  return isa == Isa::Generic;
#endif
}

Isa active_isa() {
  static const Isa isa = choose_isa();
  return isa;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::Avx512: return "avx512";
    case Isa::Avx2Fma: return "avx2";
    default: return "generic";
  }
}

int panel_width() { return width_of(active_isa()); }

const char* build_level() {
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  return "x86-64-v4";
#elif defined(__AVX2__) && defined(__FMA__)
  return "x86-64-v3";
#elif defined(__x86_64__)
  return "x86-64";
#else
  return "other";
#endif
}

namespace {
// The kernel of the active instruction set, of the three of one operation.
template <typename Args>
void run_active(void (*generic)(const Args&), void (*avx2)(const Args&), void (*avx512)(const Args&),
                const Args& args) {
  switch (active_isa()) {
    case Isa::Avx512: avx512(args); break;
    case Isa::Avx2Fma: avx2(args); break;
    default: generic(args); break;
  }
}
}  // namespace

PackedMatrix::PackedMatrix(const float* w, int n, int k, std::ptrdiff_t ldw, int width)
    : rows_(n), depth_(k), width_(width > 0 ? width : panel_width()) {
  if (width_ != 4 && width_ != 8 && width_ != 16)
    throw ConfigError("PackedMatrix: panel width " + std::to_string(width_) + " is not 4, 8 or 16");
  panels_ = (rows_ + width_ - 1) / width_;
  const size_t count = static_cast<size_t>(panels_) * depth_ * width_;
  constexpr std::align_val_t kAlign{64};
  float* data = static_cast<float*>(::operator new[](std::max<size_t>(1, count) * sizeof(float), kAlign));
  std::shared_ptr<const float> owner(data, [](const float* p) {
    ::operator delete[](const_cast<float*>(p), std::align_val_t{64});
  });
  for (size_t i = 0; i < count; ++i) data[i] = 0.0f;
  for (int o = 0; o < rows_; ++o)
    for (int j = 0; j < depth_; ++j)
      data[(static_cast<size_t>(o / width_) * depth_ + j) * width_ + o % width_] = w[o * ldw + j];
  storage_ = std::move(owner);
}

void gemm(const float* a, std::ptrdiff_t lda, std::ptrdiff_t m, const PackedMatrix& w,
          const float* bias, float* y, std::ptrdiff_t ldy, bool accumulate, bool relu) {
  if (m == 0 || w.rows() == 0) return;
  const GemmArgs g{a, lda, m, w.depth(), w.data(), w.panels(), bias, y, ldy, w.rows(), accumulate, relu};
  const Isa isa = active_isa();
  if (w.width() != width_of(isa))
    throw ConfigError("gemm: weights packed for panel width " + std::to_string(w.width()) +
                      ", the " + isa_name(isa) + " kernel reads " + std::to_string(width_of(isa)));
  run_active(gemm_generic, gemm_avx2, gemm_avx512, g);
}

CellHeadWeights::CellHeadWeights(const float* w_hidden, const float* b_hidden, const float* w_out,
                                 float b_out, int hidden, int in, int width)
    : hidden_(hidden), in_(in), width_(width > 0 ? width : panel_width()), b_out_(b_out) {
  if (width_ != 4 && width_ != 8 && width_ != 16)
    throw ConfigError("CellHeadWeights: width " + std::to_string(width_) + " is not 4, 8 or 16");
  if (!fits(hidden_, width_) || in_ < 1)
    throw ConfigError("CellHeadWeights: " + std::to_string(hidden_) + " hidden units, " +
                      std::to_string(in_) + " inputs: the kernels take 1 to " +
                      std::to_string(kMaxVectors * width_) + " hidden units and at least one input");
  padded_ = (hidden_ + width_ - 1) / width_ * width_;
  const size_t count = static_cast<size_t>(in_ + 2) * padded_;
  constexpr std::align_val_t kAlign{64};
  float* data = static_cast<float*>(::operator new[](count * sizeof(float), kAlign));
  std::shared_ptr<const float> owner(data, [](const float* p) {
    ::operator delete[](const_cast<float*>(p), std::align_val_t{64});
  });
  for (size_t i = 0; i < count; ++i) data[i] = 0.0f;
  for (int o = 0; o < hidden_; ++o) {
    for (int j = 0; j < in_; ++j) data[static_cast<size_t>(j) * padded_ + o] = w_hidden[o * in_ + j];
    data[static_cast<size_t>(in_) * padded_ + o] = b_hidden[o];
    data[static_cast<size_t>(in_ + 1) * padded_ + o] = w_out[o];
  }
  storage_ = std::move(owner);
}

void cell_head(const CellHeadWeights& w, const CellHeadArgs& args) {
  if (args.n <= 0) return;
  const Isa isa = active_isa();
  if (w.empty() || w.width() != width_of(isa) || args.weights != w.data() ||
      args.hidden_padded != w.hidden_padded() || 2 * args.feat_dim + args.geom_dim != w.in() ||
      args.feat_dim < 0 || args.feat_dim > kCellHeadMaxFeatDim || args.geom_dim < 0)
    throw ConfigError("cell_head: weights packed for width " + std::to_string(w.width()) + ", " +
                      std::to_string(w.in()) + " inputs; the " + isa_name(isa) + " kernel reads width " +
                      std::to_string(width_of(isa)) + ", " + std::to_string(args.feat_dim) +
                      " + " + std::to_string(args.feat_dim) + " + " + std::to_string(args.geom_dim) +
                      " inputs (feature rows of at most " + std::to_string(kCellHeadMaxFeatDim) + ")");
  run_active(cell_head_generic, cell_head_avx2, cell_head_avx512, args);
}

void softmax_rows(const SoftmaxArgs& args) {
  if (args.rows <= 0 || args.cols <= 0) return;
  run_active(softmax_rows_generic, softmax_rows_avx2, softmax_rows_avx512, args);
}

void gru_gates(const GruGatesArgs& args) {
  if (args.rows == 0 || args.channels == 0) return;
  run_active(gru_gates_generic, gru_gates_avx2, gru_gates_avx512, args);
}

}  // namespace gohome::kernels
