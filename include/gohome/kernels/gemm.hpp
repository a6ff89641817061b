#pragma once
// The matrix-product kernel behind every packed product of the network: y = [bias] + a W^T.
// One kernel per instruction set, chosen once per process from the CPU's features, so that one
// binary runs on any x86-64 CPU and uses AVX-512 or AVX2+FMA where they exist.
// GOHOME_KERNEL=generic|avx2|avx512 in the environment forces one (tests use it for the plain
// path); a forced kernel the CPU cannot run is refused with an error.
#include <cstddef>
#include <memory>

namespace gohome::kernels {

enum class Isa { Generic, Avx2Fma, Avx512 };

// The kernel this process uses (decided on the first call, then fixed: packed weights depend on it).
Isa active_isa();
const char* isa_name(Isa isa);
// Floats per SIMD panel of the active kernel: 4 (generic), 8 (AVX2), 16 (AVX-512).
int panel_width();
// The instruction-set level this build of the core was compiled for: "x86-64-v4" (AVX-512),
// "x86-64-v3" (AVX2, FMA), "x86-64" (baseline) or "other" (not x86-64). With glibc-hwcaps
// (CMakeLists.txt) it says which of the installed builds the loader chose for this CPU.
const char* build_level();

// A weight matrix W (n, k) repacked once for y = a W^T: column panels of panel_width() outputs,
// depth-major inside a panel, zero-padded, 64-byte aligned. The kernel reads it as is, so no
// operand packing happens per call.
class PackedMatrix {
 public:
  PackedMatrix() = default;
  // w: row-major (n, k) with row stride ldw; width: the panel width of the kernel that will read
  // it (0: the active kernel's).
  PackedMatrix(const float* w, int n, int k, std::ptrdiff_t ldw, int width = 0);
  int rows() const { return rows_; }    // n: outputs
  int depth() const { return depth_; }  // k
  int panels() const { return panels_; }
  int width() const { return width_; }  // panel width it was packed for
  const float* data() const { return storage_.get(); }  // panel p starts at p * depth * width

 private:
  int rows_ = 0, depth_ = 0, panels_ = 0, width_ = 0;
  std::shared_ptr<const float> storage_;  // immutable once packed: copies share it
};

// One product: a (m, k) row-major with row stride lda; y (m, n) with stride ldy. Plain data only:
// the per-ISA kernels are compiled with other flags and must not call shared inline code.
struct GemmArgs {
  const float* a;
  std::ptrdiff_t lda;
  std::ptrdiff_t m;
  int k;
  const float* w;     // PackedMatrix panels, for the kernel's width
  int panels;
  const float* bias;  // n values, or nullptr
  float* y;
  std::ptrdiff_t ldy;
  int n;
  bool accumulate;  // y += a W^T (bias ignored)
  bool relu;        // clamp the result at 0
};

// y = [bias] + a W^T with the active kernel (W: w, whose width must be panel_width()).
void gemm(const float* a, std::ptrdiff_t lda, std::ptrdiff_t m, const PackedMatrix& w,
          const float* bias, float* y, std::ptrdiff_t ldy, bool accumulate, bool relu);

// The kernels themselves, for tests and benchmarks that compare paths: each needs its ISA
// (cpu_supports) and W packed for its width. Same sums in depth order on every path, fused
// multiply-adds where the ISA has them.
void gemm_generic(const GemmArgs& args);
void gemm_avx2(const GemmArgs& args);
void gemm_avx512(const GemmArgs& args);
bool cpu_supports(Isa isa);

}  // namespace gohome::kernels
