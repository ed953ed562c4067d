// No learner allocates heap memory in an update after its first few: every buffer is sized when
// the learner is built. Counted by replacing malloc and its relatives in this test program (so it
// is its own executable, and not built under AddressSanitizer, which replaces them itself).
// Allocations made inside oneDNN's GEMM calls are counted apart: its sgemm takes a packing
// buffer and its matmul primitive an argument map on every call, which no caller can avoid
// (docs/performance.md#allocations).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "algo/registry.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/gemm.h"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
std::atomic<bool> counting{false};
std::atomic<long long> own_allocations{0}, library_allocations{0};
bool trap_at_first = false;

void count() {
  if (!counting.load(std::memory_order_relaxed)) return;
  if (edac::nn::inside_gemm_library())
    library_allocations.fetch_add(1, std::memory_order_relaxed);
  else if (own_allocations.fetch_add(1, std::memory_order_relaxed) == 0 && trap_at_first)
    __builtin_trap();  // EDAC_TRAP_AT_ALLOCATION=1 under gdb: the stack of the first one
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
int posix_memalign(void** p, std::size_t alignment, std::size_t n) {
  count();
  *p = __libc_memalign(alignment, n);
  return *p ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
}

namespace edac {
namespace {

struct Counts {
  long long own = 0, library = 0;
};

// Builds `algorithm` through the registry (as `edac train` does), runs 3 updates to let every
// lazily sized buffer reach its size, then counts allocations over 100 more.
Counts allocations_per_100_updates(const std::string& algorithm, nn::Precision precision) {
  algo::LearnerSettings s;
  s.num_critics = 5;
  s.batch_size = 64;
  s.hidden_dim = 64;
  s.precision = nn::to_string(precision);
  const algo::LearnerEntry& entry = algo::find_learner(algorithm);
  if (entry.resolve_defaults) entry.resolve_defaults(s);
  const algo::LearnerContext context{17, 6, 1};
  ThreadPool pool(2, nn::init_kernel_thread);
  std::unique_ptr<algo::Learner> learner = entry.make(s, context, pool);

  const int B = s.batch_size;
  Rng rng(2, "allocations");
  std::vector<float> obs(B * 17), act(B * 6), rew(B), next(B * 17), term(B, 0.f);
  auto fill = [&] {
    for (auto& x : obs) x = float(rng.uniform(-1, 1));
    for (auto& x : act) x = float(rng.uniform(-0.9, 0.9));
    for (auto& x : rew) x = float(rng.uniform(-1, 1));
    for (auto& x : next) x = float(rng.uniform(-1, 1));
  };
  const algo::Batch<float> batch{obs, act, rew, next, term};
  double sink = 0;
  for (int k = 0; k < 3; ++k) {
    fill();
    sink += learner->update(batch)[0].second;
  }
  own_allocations = library_allocations = 0;
  trap_at_first = std::getenv("EDAC_TRAP_AT_ALLOCATION") != nullptr;
  counting = true;
  for (int k = 0; k < 100; ++k) {
    fill();
    sink += learner->update(batch)[0].second;
  }
  counting = false;
  EXPECT_TRUE(std::isfinite(sink));
  return {own_allocations.load(), library_allocations.load()};
}

class Allocations : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

TEST_P(Allocations, NoneInAnUpdateAfterTheFirst) {
  const auto [algorithm, precision_name] = GetParam();
  const nn::Precision precision = nn::parse_precision(precision_name);
  try {
    nn::require_precision_supported(precision);
  } catch (const Error& e) {
    GTEST_SKIP() << e.what();
  }
  const Counts c = allocations_per_100_updates(algorithm, precision);
  EXPECT_EQ(c.own, 0) << algorithm << " " << precision_name << " allocated " << c.own << " times in 100 updates";
  std::printf("%s %s: %lld allocations by edac, %lld inside oneDNN, in 100 updates\n", algorithm, precision_name, c.own,
              c.library);
}

INSTANTIATE_TEST_SUITE_P(EveryLearner, Allocations,
                         ::testing::Combine(::testing::Values("edac", "sac-n", "cql", "bc"),
                                            ::testing::Values("fp32", "bf16")),
                         [](const ::testing::TestParamInfo<Allocations::ParamType>& p) {
                           std::string name = std::string(std::get<0>(p.param)) + "_" + std::get<1>(p.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace edac
