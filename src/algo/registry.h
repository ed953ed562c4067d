// The learner registry: every offline learner `edac train` can run, one entry each, by name.
// An entry says which keys the learner reads, fills and checks what depends on its name
// (eta's default, eta = 0 for sac-n), builds the learner, and estimates its memory before it
// is built. Nothing else compares learner names: adding a learner is its own files plus one
// line in registry.cpp (and its presets under configs/).
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "algo/learner_settings.h"
#include "core/thread_pool.h"

namespace edac::algo {

// What a learner is built for, besides its settings.
struct LearnerContext {
  int obs_dim = 0, act_dim = 0;
  std::uint64_t seed = 0;  // the run's train_seed
};

struct LearnerEntry {
  std::string name;  // the `algorithm` value
  std::string summary;
  // The learner keys it reads; --help marks the others as unused by it.
  std::vector<std::string> keys;
  // Fills settings that default by learner (may be empty).
  std::function<void(LearnerSettings&)> resolve_defaults;
  // Checks that only this learner makes (the key table checks each key's range), on settings
  // with resolve_defaults applied.
  std::function<std::optional<SettingProblem>(const LearnerSettings&)> validate;
  // Builds the learner from settings with resolve_defaults applied.
  std::function<std::unique_ptr<Learner>(const LearnerSettings&, const LearnerContext&, ThreadPool&)> make;
  // Bytes the learner will hold, from measured factors (see each learner's estimate).
  std::function<double(const LearnerSettings&, const LearnerContext&)> estimated_bytes;
  // The model FLOP count of one update: 2 × the multiply-adds of every dense-layer pass it makes,
  // elementwise work not counted (`edac bench update`'s GFLOP/s; each learner's model is beside
  // its entry).
  std::function<double(const LearnerSettings&, const LearnerContext&)> update_flops;
};

// Throws edac::Error naming the registered learners (and the nearest name) for an unknown one.
const LearnerEntry& find_learner(const std::string& name);
std::vector<std::string> learner_names();
// Adds a learner (a plug-in, a test's toy learner). Throws if the name is taken.
void register_learner(LearnerEntry entry);

// The built-in entries, defined beside each learner.
LearnerEntry edac_entry();
LearnerEntry sac_n_entry();
LearnerEntry cql_entry();
LearnerEntry bc_entry();

// Multiply-adds per row of an MLP in → `layers` × width → out (the FLOP models).
double mlp_macs_per_row(double in, double width, double layers, double out);

// The memory model the built-in learners share: about six copies of the parameters (weights,
// targets, gradients, two Adam moments, scratch) and three activation buffers per member and
// batch row, 4 bytes each. Measured with `edac bench update` (peak RSS for N = 10..200, hidden
// 256..1024, batch 256..2048): the estimate runs 5-20 % over the measured peak.
double mlp_parameter_count(double in, double width, double layers, double out);
double network_bytes(double members, double params, double rows, double layers, double width);

}  // namespace edac::algo
