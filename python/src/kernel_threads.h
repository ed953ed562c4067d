// The calling thread's OpenMP setting, which the engine's kernels read (nn/gemm.h): set to one
// thread while edac computes on a Python thread, as the edac command runs its kernels, and
// restored afterwards so that other libraries in the process (NumPy, PyTorch) keep theirs.
#pragma once
#include <omp.h>

namespace edac::python {

class RestoreKernelThreads {
 public:
  RestoreKernelThreads() : before_(omp_get_max_threads()) {}
  ~RestoreKernelThreads() { omp_set_num_threads(before_); }
  RestoreKernelThreads(const RestoreKernelThreads&) = delete;
  RestoreKernelThreads& operator=(const RestoreKernelThreads&) = delete;

 private:
  int before_;
};

// One thread until the end of the scope: the same actions bit for bit as `edac eval`.
class OneKernelThread : public RestoreKernelThreads {
 public:
  OneKernelThread() { omp_set_num_threads(1); }
};

}  // namespace edac::python
