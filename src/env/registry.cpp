// The env registry: names, D4RL ids and constructors. Adding an env is its own file plus one
// line here; an unknown name is an error everywhere.
#include <algorithm>

#include "core/error.h"
#include "core/text.h"
#include "env/envs.h"

namespace edac::env {
namespace {

const std::vector<EnvEntry>& entries() {
  static const std::vector<EnvEntry> table = {half_cheetah_entry(), hopper_entry(), walker2d_entry()};
  return table;
}

const EnvEntry& find_env(const std::string& name) {
  for (const auto& e : entries())
    if (name == e.spec.name || name.rfind(e.spec.name + "-", 0) == 0) return e;
  const std::string near = nearest(name, env_names());
  throw Error("unknown environment '" + name + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
              "; known: " + join(env_names()) + " (D4RL ids such as hopper-medium-v2 are accepted too)");
}

}  // namespace

const std::vector<std::string>& env_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& e : entries()) out.push_back(e.spec.name);
    return out;
  }();
  return names;
}

std::string resolve_env_name(const std::string& name) { return find_env(name).spec.name; }

std::unique_ptr<Environment> make_env(const std::string& name) { return find_env(name).make(); }

EnvSpec env_spec(const std::string& name) { return find_env(name).spec; }

}  // namespace edac::env
