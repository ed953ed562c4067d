// The GEMM provider. Row-major C[M×N] = alpha · op(A) · op(B) + beta · C, where op(A) is
// A (stored M×K, leading dimension lda) or Aᵀ (stored K×M), and likewise for B.
//
// float goes to oneDNN: its sgemm in fp32, or, in bf16 precision, its matmul primitive with
// A and B rounded to bfloat16 and fp32 accumulation and output (AMX or AVX512_BF16 kernels,
// chosen by oneDNN at run time). Chosen by measurement (docs/performance.md#gemm-provider).
// double is a plain loop, used by the gradient checks in tests; it ignores the precision.
#pragma once
#include <cstdint>
#include <string>

namespace edac::nn {

void gemm(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
          const float* B, int ldb, float beta, float* C, int ldc);
void gemm(bool trans_a, bool trans_b, int M, int N, int K, double alpha, const double* A, int lda,
          const double* B, int ldb, double beta, double* C, int ldc);

// The B operand of a run of GEMMs that share it: a layer's weights, multiplied with one row
// block of a large batch after another (nn/mlp.cpp). In bf16 precision it is rounded once,
// into this thread's buffer `slot` (0 .. kSharedSlots-1), instead of by every GEMM; in fp32 it
// is the matrix itself. It stays valid while B is unchanged and the slot is not shared again.
constexpr int kSharedSlots = 8;
template <class T>
struct SharedB {
  bool trans = false;  // op(B) = Bᵀ, B stored N×K
  int K = 0, N = 0;
  const T* data = nullptr;
  int ld = 0;
  const std::uint16_t* bf16 = nullptr;  // the dense rounded copy, as stored (bf16 precision only)
};
SharedB<float> share_b(int slot, bool trans_b, int K, int N, const float* B, int ldb);
SharedB<double> share_b(int slot, bool trans_b, int K, int N, const double* B, int ldb);
void gemm(bool trans_a, int M, int N, int K, float alpha, const float* A, int lda, const SharedB<float>& B, float beta,
          float* C, int ldc);
void gemm(bool trans_a, int M, int N, int K, double alpha, const double* A, int lda, const SharedB<double>& B,
          double beta, double* C, int ldc);

// Sets this thread's OpenMP threads to one, as a thread pool's threads want: every GEMM above
// runs oneDNN on the calling thread alone anyway (edac parallelises over ensemble members
// itself, and a result must not depend on the core count), restoring the caller's setting.
void init_kernel_thread();

// The precision of the float GEMMs' inputs. Everything else (weights, Adam, reductions,
// losses, the EDAC cosine terms) stays fp32 (docs/performance.md#bf16-training).
enum class Precision { fp32, bf16 };
// "fp32" or "bf16"; anything else is an edac::Error listing both.
Precision parse_precision(const std::string& name);
std::string to_string(Precision precision);
// Throws edac::Error when this CPU has no bf16 matmul kernel in oneDNN (it needs AVX512_BF16
// or AMX; without them oneDNN would run a reference loop hundreds of times slower).
void require_precision_supported(Precision precision);

// The precision of the float GEMMs on this thread while the scope lives (fp32 outside any
// scope). A learner opens one around its update on every thread that runs its kernels, so
// a bf16 learner and an fp32 evaluation can share threads.
//
// `bounds` (the most rows and the widest matrix side any GEMM of the scope will have) sizes the
// thread's bf16 buffers on entry, so that no later GEMM grows them: a learner's update then
// allocates nothing whichever thread runs which task.
struct GemmBounds {
  int rows = 0, width = 0;
};
class PrecisionScope {
 public:
  explicit PrecisionScope(Precision precision, GemmBounds bounds = {});
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  Precision previous_;
};
Precision current_precision();

// Rounds to the nearest bfloat16 (ties to even) and back: what a bf16 GEMM sees of x.
float round_to_bf16(float x);

// True while this thread is inside a oneDNN call. oneDNN allocates a few small blocks per
// call (its sgemm a packing buffer, its matmul an argument map), which no caller can avoid;
// the allocation-counting test tells those apart from edac's own with this.
bool inside_gemm_library();

}  // namespace edac::nn
