// The GEMM provider. Row-major C[M×N] = alpha · op(A) · op(B) + beta · C, where op(A) is
// A (stored M×K, leading dimension lda) or Aᵀ (stored K×M), and likewise for B.
//
// float goes to oneDNN's sgemm, chosen by measurement on the development machine
// (AMD Zen 5, one thread, 256×256×256): oneDNN 2.6 sgemm 207–220 GFLOP/s for NN, NT and TN
// alike, against ~100 for Debian's OpenBLAS with its default kernel selection.
// oneDNN dispatches to AVX-512 or AVX2 kernels at run time.
// double is a plain loop, used by the gradient checks in tests.
#pragma once

namespace edac::nn {

void gemm(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
          const float* B, int ldb, float beta, float* C, int ldc);
void gemm(bool trans_a, bool trans_b, int M, int N, int K, double alpha, const double* A, int lda,
          const double* B, int ldb, double beta, double* C, int ldc);

// Call once on every thread that runs kernels: oneDNN's GEMM runs on the calling thread only,
// because edac parallelises over ensemble members itself.
void init_kernel_thread();

}  // namespace edac::nn
