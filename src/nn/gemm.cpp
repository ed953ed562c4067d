#include "nn/gemm.h"

#include <oneapi/dnnl/dnnl.h>
#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/aligned.h"
#include "core/error.h"

namespace edac::nn {
namespace {

thread_local Precision thread_precision = Precision::fp32;
thread_local bool in_library = false;

// Around every oneDNN call. Its kernels run on the calling thread alone (edac parallelises over
// ensemble members itself), so that their summation order, and with it a result's last bits,
// never depends on the core count: with OpenMP's default of one thread per core, a batch-1
// actor product split its sums, and `edac render` played another episode than `edac eval`.
// The caller's own OpenMP setting is restored afterwards.
struct LibraryCall {
  int caller_threads = omp_get_max_threads();
  LibraryCall() {
    in_library = true;
    if (caller_threads != 1) omp_set_num_threads(1);
  }
  ~LibraryCall() {
    if (caller_threads != 1) omp_set_num_threads(caller_threads);
    in_library = false;
  }
  LibraryCall(const LibraryCall&) = delete;
  LibraryCall& operator=(const LibraryCall&) = delete;
};

void check(dnnl_status_t status, const char* what) {
  if (status != dnnl_success)
    throw Error(std::string("oneDNN ") + what + " failed (status " + std::to_string(static_cast<int>(status)) + ")");
}

std::uint16_t to_bf16_bits(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  const std::uint32_t rounded = (u + 0x7fffu + ((u >> 16) & 1u)) >> 16;  // to nearest, ties to even
  const bool nan = (u & 0x7fffffffu) > 0x7f800000u;
  return static_cast<std::uint16_t>(nan ? (u >> 16) | 0x40u : rounded);  // a NaN stays a NaN
}

void pack_row_portable(int n, const float* src, std::uint16_t* dst) {
  for (int c = 0; c < n; ++c) dst[c] = to_bf16_bits(src[c]);
}

// The same rounding with AVX512_BF16's conversion instruction, 32 values at a time. bf16
// precision is only allowed where oneDNN has a bf16 kernel, and every such CPU has it.
__attribute__((target("avx512f,avx512bw,avx512bf16"))) void pack_row_avx512(int n, const float* src,
                                                                             std::uint16_t* dst) {
  int c = 0;
  for (; c + 32 <= n; c += 32) {
    const __m512 lo = _mm512_loadu_ps(src + c), hi = _mm512_loadu_ps(src + c + 16);
    _mm512_storeu_si512(dst + c, reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo)));
  }
  for (; c < n; ++c) dst[c] = to_bf16_bits(src[c]);
}

using PackRow = void (*)(int, const float*, std::uint16_t*);
PackRow choose_pack_row() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512bf16") ? pack_row_avx512 : pack_row_portable;
}

// rows × cols of a row-major matrix with leading dimension ld, packed into a dense bf16 copy.
void pack_bf16(int rows, int cols, const float* src, int ld, std::uint16_t* dst) {
  static const PackRow pack_row = choose_pack_row();
  if (ld == cols) {
    pack_row(rows * cols, src, dst);
    return;
  }
  for (int r = 0; r < rows; ++r)
    pack_row(cols, src + static_cast<std::size_t>(r) * ld, dst + static_cast<std::size_t>(r) * cols);
}

// One matmul primitive per GEMM shape, made on first use and kept: an update uses a few dozen
// shapes, each many times. A and B are always dense bf16 copies, so their leading dimensions
// are not part of the key.
struct Bf16Matmul {
  bool trans_a, trans_b;
  int M, N, K, ldc;
  float alpha, beta;
  dnnl_primitive_t primitive = nullptr;
  dnnl_memory_t a = nullptr, b = nullptr, c = nullptr, scratch = nullptr;
  std::size_t scratch_bytes = 0;
};

dnnl_memory_desc_t matrix_desc(int rows, int cols, bool transposed_storage, int ld, dnnl_data_type_t type) {
  dnnl_memory_desc_t md;
  const dnnl_dims_t dims{rows, cols};
  // A logical rows × cols matrix stored as itself (row stride ld) or as its transpose.
  const dnnl_dims_t strides{transposed_storage ? 1 : ld, transposed_storage ? ld : 1};
  check(dnnl_memory_desc_init_by_strides(&md, 2, dims, type, strides), "memory descriptor");
  return md;
}

class Bf16Context {
 public:
  Bf16Context() {
    check(dnnl_engine_create(&engine_, dnnl_cpu, 0), "engine creation");
    check(dnnl_stream_create(&stream_, engine_, dnnl_stream_default_flags), "stream creation");
    matmuls_.reserve(kShapes);
  }
  ~Bf16Context() {
    for (Bf16Matmul& m : matmuls_) {
      for (dnnl_memory_t mem : {m.a, m.b, m.c, m.scratch})
        if (mem) dnnl_memory_destroy(mem);
      if (m.primitive) dnnl_primitive_destroy(m.primitive);
    }
    dnnl_stream_destroy(stream_);
    dnnl_engine_destroy(engine_);
  }
  Bf16Context(const Bf16Context&) = delete;
  Bf16Context& operator=(const Bf16Context&) = delete;

  void gemm(bool ta, bool tb, int M, int N, int K, float alpha, const float* A, int lda, const float* B, int ldb,
            float beta, float* C, int ldc) {
    const std::size_t b_size = static_cast<std::size_t>(K) * N;
    if (b_.size() < b_size) b_.resize(b_size);  // a PrecisionScope's bounds sized these already
    if (tb) pack_bf16(N, K, B, ldb, b_.data()); else pack_bf16(K, N, B, ldb, b_.data());
    multiply(ta, tb, M, N, K, alpha, A, lda, b_.data(), beta, C, ldc);
  }

  // The rounded copy of B made once for the GEMMs that share it.
  const std::uint16_t* share(int slot, bool tb, int K, int N, const float* B, int ldb) {
    AlignedVector<std::uint16_t>& packed = shared_[static_cast<std::size_t>(slot)];
    const std::size_t size = static_cast<std::size_t>(K) * N;
    if (packed.size() < size) packed.resize(size);
    if (tb) pack_bf16(N, K, B, ldb, packed.data()); else pack_bf16(K, N, B, ldb, packed.data());
    return packed.data();
  }

  // C = alpha·op(A)·op(B) + beta·C with B already rounded into a dense copy of its storage.
  void multiply(bool ta, bool tb, int M, int N, int K, float alpha, const float* A, int lda, const std::uint16_t* B16,
                float beta, float* C, int ldc) {
    // A row count that changes from update to update (the rows where a member is the minimum)
    // is padded to a multiple of 32 with zero rows, so that a few primitives serve every count
    // instead of one being made for each new count.
    const int Mp = ta || M % 32 == 0 ? M : (M + 31) / 32 * 32;
    const std::size_t a_size = static_cast<std::size_t>(Mp) * K;
    if (a_.size() < a_size) a_.resize(a_size);
    if (ta) pack_bf16(K, M, A, lda, a_.data()); else pack_bf16(M, K, A, lda, a_.data());
    if (Mp > M) std::fill(a_.begin() + static_cast<std::ptrdiff_t>(M) * K, a_.begin() + static_cast<std::ptrdiff_t>(a_size), 0);
    float* out = C;
    int ld_out = ldc;
    if (Mp > M) {
      if (c_.size() < static_cast<std::size_t>(Mp) * N) c_.resize(static_cast<std::size_t>(Mp) * N);
      out = c_.data();
      ld_out = N;
      if (beta != 0.0f)
        for (int r = 0; r < M; ++r) std::copy_n(C + static_cast<std::size_t>(r) * ldc, N, out + static_cast<std::size_t>(r) * N);
    }
    Bf16Matmul& m = find(ta, tb, Mp, N, K, alpha, beta, ld_out);
    {
      const LibraryCall call;
      check(dnnl_memory_set_data_handle(m.a, a_.data()), "set_data_handle");
      check(dnnl_memory_set_data_handle(m.b, const_cast<std::uint16_t*>(B16)), "set_data_handle");
      check(dnnl_memory_set_data_handle(m.c, out), "set_data_handle");
      if (m.scratch) check(dnnl_memory_set_data_handle(m.scratch, scratch_.data()), "set_data_handle");
      const dnnl_exec_arg_t args[4] = {
          {DNNL_ARG_SRC, m.a}, {DNNL_ARG_WEIGHTS, m.b}, {DNNL_ARG_DST, m.c}, {DNNL_ARG_SCRATCHPAD, m.scratch}};
      check(dnnl_primitive_execute(m.primitive, stream_, m.scratch ? 4 : 3, args), "bf16 matmul");
    }
    if (out != C)
      for (int r = 0; r < M; ++r) std::copy_n(out + static_cast<std::size_t>(r) * N, N, C + static_cast<std::size_t>(r) * ldc);
  }

  void reserve(GemmBounds bounds) {
    const std::size_t n = static_cast<std::size_t>((bounds.rows + 31) / 32 * 32) * bounds.width;
    if (a_.size() < n) a_.resize(n);
    if (b_.size() < n) b_.resize(n);
    if (c_.size() < n) c_.resize(n);
    const std::size_t square = static_cast<std::size_t>(bounds.width) * bounds.width;
    for (AlignedVector<std::uint16_t>& packed : shared_)
      if (packed.size() < square) packed.resize(square);
  }

  // The implementation oneDNN picks for a bf16 GEMM of this size ("brg:avx512_core_amx_bf16", ...).
  std::string implementation(int M, int N, int K) {
    const Bf16Matmul& m = find(false, false, M, N, K, 1.0f, 0.0f, N);
    const_dnnl_primitive_desc_t pd = nullptr;
    check(dnnl_primitive_get_primitive_desc(m.primitive, &pd), "primitive query");
    const char* info = nullptr;
    check(dnnl_primitive_desc_query(pd, dnnl_query_impl_info_str, 0, &info), "primitive query");
    return info ? info : "";
  }

 private:
  Bf16Matmul& find(bool ta, bool tb, int M, int N, int K, float alpha, float beta, int ldc) {
    for (Bf16Matmul& m : matmuls_)
      if (m.trans_a == ta && m.trans_b == tb && m.M == M && m.N == N && m.K == K && m.ldc == ldc && m.alpha == alpha &&
          m.beta == beta)
        return m;
    return create(ta, tb, M, N, K, alpha, beta, ldc);
  }

  Bf16Matmul& create(bool ta, bool tb, int M, int N, int K, float alpha, float beta, int ldc) {
    // More shapes than an update has means a caller's shapes keep changing: say so rather than
    // grow without bound.
    require(matmuls_.size() < kShapes, "bf16 GEMM: more than 512 distinct GEMM shapes on one thread");
    Bf16Matmul m{ta, tb, M, N, K, ldc, alpha, beta};
    const LibraryCall call;
    const dnnl_memory_desc_t a = matrix_desc(M, K, ta, ta ? M : K, dnnl_bf16);
    const dnnl_memory_desc_t b = matrix_desc(K, N, tb, tb ? K : N, dnnl_bf16);
    const dnnl_memory_desc_t c = matrix_desc(M, N, false, ldc, dnnl_f32);
    dnnl_matmul_desc_t desc;
    check(dnnl_matmul_desc_init(&desc, &a, &b, nullptr, &c), "matmul descriptor");
    dnnl_primitive_attr_t attr = nullptr;
    check(dnnl_primitive_attr_create(&attr), "attribute creation");
    check(dnnl_primitive_attr_set_scratchpad_mode(attr, dnnl_scratchpad_mode_user), "scratchpad mode");
    if (alpha != 1.0f) check(dnnl_primitive_attr_set_output_scales(attr, 1, 0, &alpha), "output scale");
    dnnl_post_ops_t post_ops = nullptr;
    if (beta != 0.0f) {
      // C = alpha·AB + beta·C: the sum post-op adds beta times what C held.
      check(dnnl_post_ops_create(&post_ops), "post-op creation");
      check(dnnl_post_ops_append_sum(post_ops, beta), "sum post-op");
      check(dnnl_primitive_attr_set_post_ops(attr, post_ops), "post-ops");
    }
    dnnl_primitive_desc_t pd = nullptr;
    const dnnl_status_t made = dnnl_primitive_desc_create(&pd, &desc, attr, engine_, nullptr);
    if (post_ops) dnnl_post_ops_destroy(post_ops);
    dnnl_primitive_attr_destroy(attr);
    check(made, "bf16 matmul creation");
    const dnnl_memory_desc_t* scratch = dnnl_primitive_desc_query_md(pd, dnnl_query_scratchpad_md, 0);
    m.scratch_bytes = scratch ? dnnl_memory_desc_get_size(scratch) : 0;
    check(dnnl_primitive_create(&m.primitive, pd), "bf16 matmul creation");
    check(dnnl_memory_create(&m.a, &a, engine_, DNNL_MEMORY_NONE), "memory creation");
    check(dnnl_memory_create(&m.b, &b, engine_, DNNL_MEMORY_NONE), "memory creation");
    check(dnnl_memory_create(&m.c, &c, engine_, DNNL_MEMORY_NONE), "memory creation");
    if (m.scratch_bytes > 0) {
      check(dnnl_memory_create(&m.scratch, scratch, engine_, DNNL_MEMORY_NONE), "memory creation");
      if (scratch_.size() < m.scratch_bytes) scratch_.resize(m.scratch_bytes);
    }
    dnnl_primitive_desc_destroy(pd);
    matmuls_.push_back(m);  // within the capacity reserved at construction
    return matmuls_.back();
  }

  static constexpr std::size_t kShapes = 512;
  dnnl_engine_t engine_ = nullptr;
  dnnl_stream_t stream_ = nullptr;
  std::vector<Bf16Matmul> matmuls_;
  AlignedVector<std::uint16_t> a_, b_;
  AlignedVector<float> c_;  // the padded rows' output
  std::array<AlignedVector<std::uint16_t>, kSharedSlots> shared_;
  AlignedVector<unsigned char> scratch_;
};

Bf16Context& bf16_context() {
  thread_local Bf16Context context;
  return context;
}

}  // namespace

void init_kernel_thread() { omp_set_num_threads(1); }

Precision parse_precision(const std::string& name) {
  if (name == "fp32") return Precision::fp32;
  if (name == "bf16") return Precision::bf16;
  throw Error("unknown precision '" + name + "'; valid: fp32, bf16");
}

std::string to_string(Precision precision) { return precision == Precision::bf16 ? "bf16" : "fp32"; }

void require_precision_supported(Precision precision) {
  if (precision != Precision::bf16) return;
  const std::string impl = bf16_context().implementation(256, 256, 256);
  if (impl.find("ref") != std::string::npos || impl.find("bf16") == std::string::npos)
    throw Error("precision bf16: this CPU has no bf16 matrix unit oneDNN can use (it needs AVX512_BF16 or AMX; oneDNN "
                "offers only '" + impl + "', far slower than fp32); use precision fp32");
}

PrecisionScope::PrecisionScope(Precision precision, GemmBounds bounds) : previous_(thread_precision) {
  thread_precision = precision;
  if (precision == Precision::bf16 && bounds.rows > 0) bf16_context().reserve(bounds);
}
PrecisionScope::~PrecisionScope() { thread_precision = previous_; }
Precision current_precision() { return thread_precision; }

float round_to_bf16(float x) {
  const std::uint32_t u = static_cast<std::uint32_t>(to_bf16_bits(x)) << 16;
  float y;
  std::memcpy(&y, &u, sizeof y);
  return y;
}

bool inside_gemm_library() { return in_library; }

void gemm(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
          const float* B, int ldb, float beta, float* C, int ldc) {
  if (M == 0 || N == 0) return;
  if (thread_precision == Precision::bf16 && K > 0) {
    bf16_context().gemm(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc);
    return;
  }
  const LibraryCall call;
  const dnnl_status_t status = dnnl_sgemm(trans_a ? 'T' : 'N', trans_b ? 'T' : 'N', M, N, K, alpha, A, lda, B,
                                          ldb, beta, C, ldc);
  if (status != dnnl_success)
    throw Error("oneDNN sgemm failed (status " + std::to_string(static_cast<int>(status)) + ") for M=" +
                std::to_string(M) + " N=" + std::to_string(N) + " K=" + std::to_string(K));
}

SharedB<float> share_b(int slot, bool trans_b, int K, int N, const float* B, int ldb) {
  require(slot >= 0 && slot < kSharedSlots, "share_b: slot out of range");
  SharedB<float> shared{trans_b, K, N, B, ldb, nullptr};
  if (thread_precision == Precision::bf16 && K > 0 && N > 0) shared.bf16 = bf16_context().share(slot, trans_b, K, N, B, ldb);
  return shared;
}

SharedB<double> share_b(int, bool trans_b, int K, int N, const double* B, int ldb) { return {trans_b, K, N, B, ldb, nullptr}; }

void gemm(bool trans_a, int M, int N, int K, float alpha, const float* A, int lda, const SharedB<float>& B, float beta,
          float* C, int ldc) {
  if (M == 0 || N == 0) return;
  if (thread_precision == Precision::bf16 && K > 0) {
    // Shared before this thread entered bf16 (or for other shapes): the caller's mistake.
    require(B.bf16 && B.K == K && B.N == N, "gemm: a shared B operand used with another shape or precision");
    bf16_context().multiply(trans_a, B.trans, M, N, K, alpha, A, lda, B.bf16, beta, C, ldc);
    return;
  }
  gemm(trans_a, B.trans, M, N, K, alpha, A, lda, B.data, B.ld, beta, C, ldc);
}

void gemm(bool trans_a, int M, int N, int K, double alpha, const double* A, int lda, const SharedB<double>& B,
          double beta, double* C, int ldc) {
  gemm(trans_a, B.trans, M, N, K, alpha, A, lda, B.data, B.ld, beta, C, ldc);
}

void gemm(bool trans_a, bool trans_b, int M, int N, int K, double alpha, const double* A, int lda,
          const double* B, int ldb, double beta, double* C, int ldc) {
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < N; ++j) {
      double acc = 0.0;
      for (int k = 0; k < K; ++k) {
        const double a = trans_a ? A[k * lda + i] : A[i * lda + k];
        const double b = trans_b ? B[j * ldb + k] : B[k * ldb + j];
        acc += a * b;
      }
      C[i * ldc + j] = alpha * acc + (beta == 0.0 ? 0.0 : beta * C[i * ldc + j]);
    }
  }
}

}  // namespace edac::nn
