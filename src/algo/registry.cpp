#include "algo/registry.h"

#include <deque>
#include <mutex>

#include "core/error.h"
#include "core/text.h"

namespace edac::algo {
namespace {

struct Registry {
  std::mutex mutex;
  std::deque<LearnerEntry> entries;  // references stay valid as entries are added
};

Registry& registry() {
  // One line per learner.
  static Registry r{{}, {edac_entry(), sac_n_entry(), cql_entry(), bc_entry()}};
  return r;
}

}  // namespace

const LearnerEntry& find_learner(const std::string& name) {
  Registry& r = registry();
  {
    const std::lock_guard lock(r.mutex);
    for (const auto& e : r.entries)
      if (e.name == name) return e;
  }
  const std::vector<std::string> names = learner_names();
  const std::string near = nearest(name, names);
  throw Error("unknown algorithm '" + name + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
              " (learners: " + join(names) + ")");
}

std::vector<std::string> learner_names() {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& e : r.entries) names.push_back(e.name);
  return names;
}

void register_learner(LearnerEntry entry) {
  require(!entry.name.empty() && entry.make && entry.estimated_bytes, "register_learner: an entry needs a name, make and estimated_bytes");
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  for (const auto& e : r.entries) require(e.name != entry.name, "register_learner: '" + entry.name + "' is registered already");
  r.entries.push_back(std::move(entry));
}

double mlp_macs_per_row(double in, double width, double layers, double out) {
  return in * width + (layers - 1) * width * width + width * out;
}

double mlp_parameter_count(double in, double width, double layers, double out) {
  return (in + 1) * width + (layers - 1) * (width + 1) * width + (width + 1) * out;
}

double network_bytes(double members, double params, double rows, double layers, double width) {
  return 4.0 * members * (6.0 * params + 3.0 * rows * layers * width);
}

}  // namespace edac::algo
