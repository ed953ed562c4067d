// Seeded random streams. Every stream of a run comes from the run's seed and a purpose name
// (init, sampling, policy noise, evaluation), so streams are independent and reproducible,
// and their state is plain data that checkpoints can save.
// xoshiro256++ (Blackman & Vigna) seeded through splitmix64; normals by Box-Muller written
// here, so results do not depend on the standard library's distribution code.
#pragma once
#include <array>
#include <cstdint>
#include <string_view>

namespace edac {

struct RngState {
  std::array<std::uint64_t, 4> s{};
  bool has_spare_normal = false;
  double spare_normal = 0.0;
};

class Rng {
 public:
  Rng() : Rng(0, "default") {}
  // A stream for `purpose`, derived from `seed`. Different purposes give independent streams.
  Rng(std::uint64_t seed, std::string_view purpose);

  std::uint64_t next_u64();
  // Uniform in [0, 1) with 53 random bits.
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), unbiased (Lemire's method).
  std::uint64_t below(std::uint64_t n);
  // Standard normal.
  double normal();

  const RngState& state() const { return state_; }
  void set_state(const RngState& state) { state_ = state; }

 private:
  RngState state_;
};

}  // namespace edac
