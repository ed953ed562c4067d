// What the run loop needs from every offline learner (SAC-N/EDAC, CQL, BC): one gradient step
// on a batch, the actor it trains, and a walk over its whole state (weights, optimiser
// moments, counters, random streams) so a checkpoint can save and restore it exactly.
#pragma once
#include <array>
#include <initializer_list>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/state_visitor.h"
#include "core/thread_pool.h"
#include "nn/actor.h"
#include "nn/adam.h"
#include "nn/gemm.h"

namespace edac::algo {

// One batch of transitions, row-major: observations B × obs_dim, actions B × act_dim,
// rewards B, next_observations B × obs_dim, terminals B (0 or 1; D4RL `terminals`).
template <class T>
struct Batch {
  std::span<const T> observations, actions, rewards, next_observations, terminals;
};

// Named scalar results of one update (losses, temperature, Q statistics), in a fixed order.
// Names are string literals and the values sit in the object itself, so an update returns
// them without allocating.
class UpdateMetrics {
 public:
  using Item = std::pair<const char*, double>;
  static constexpr std::size_t kCapacity = 32;
  UpdateMetrics() = default;
  UpdateMetrics(std::initializer_list<Item> items) {
    for (const Item& item : items) push_back(item.first, item.second);
  }
  void push_back(const char* name, double value) {
    require(size_ < kCapacity, "UpdateMetrics holds at most 32 metrics");
    items_[size_++] = {name, value};
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const Item& operator[](std::size_t i) const { return items_[i]; }
  const Item* begin() const { return items_.data(); }
  const Item* end() const { return items_.data() + size_; }

 private:
  std::array<Item, kCapacity> items_{};
  std::size_t size_ = 0;
};

// A learner's state is visited field by field (core/state_visitor.h) for its checkpoints.
using edac::StateVisitor;

// One Adam state as `name.m`, `name.v` and the counter `name.step`, the same in every learner.
inline void visit_adam(StateVisitor& visitor, const std::string& name, nn::AdamState<float>& state) {
  visitor.tensor(name + ".m", state.m);
  visitor.tensor(name + ".v", state.v);
  visitor.counter(name + ".step", state.step);
}

// After a load: each optimiser is stepped on every update (its counter is the learner's step)
// or on none (a fixed temperature: 0); any other counter was not written by edac, and a counter
// of 0 where the learner steps it would let Adam's bias correction restart mid-run.
struct OptimizerSteps {
  const char* name;
  const nn::AdamState<float>* state;
  bool stepped_every_update;
};
inline void check_optimizer_steps(long long step, std::initializer_list<OptimizerSteps> optimizers) {
  for (const OptimizerSteps& o : optimizers) {
    const long long expected = o.stepped_every_update ? step : 0;
    if (o.state->step != expected)
      throw Error(std::string("learner.") + o.name + ".step = " + std::to_string(o.state->step) + " where this learner " +
                  (o.stepped_every_update ? "steps it on every update (learner.step = " + std::to_string(step) + ")"
                                          : std::string("never steps it (0)")) +
                  "; the checkpoint was altered?");
  }
}

// pool.run with the learner's GEMM precision on every thread that runs a task (nn/gemm.h):
// the precision is per thread, and a pool's threads are shared with fp32 work.
template <class F>
void run_with_precision(ThreadPool& pool, nn::Precision precision, nn::GemmBounds bounds, std::size_t count, F&& task) {
  pool.run(count, [&](std::size_t i, int thread) {
    const nn::PrecisionScope scope(precision, bounds);
    task(i, thread);
  });
}

class Learner {
 public:
  virtual ~Learner() = default;
  virtual UpdateMetrics update(const Batch<float>& batch) = 0;
  virtual const nn::TanhGaussianActor<float>& actor() const = 0;
  virtual long long step() const = 0;
  virtual void visit_state(StateVisitor& visitor) = 0;
};

}  // namespace edac::algo
