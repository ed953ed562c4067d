// Env names, D4RL ids and the factory.
#include <algorithm>

#include "core/error.h"
#include "core/text.h"
#include "env/envs.h"

namespace edac::env {

const std::vector<std::string>& env_names() {
  static const std::vector<std::string> names = {"halfcheetah", "hopper", "walker2d"};
  return names;
}

std::string resolve_env_name(const std::string& name) {
  for (const auto& known : env_names())
    if (name == known || name.rfind(known + "-", 0) == 0) return known;
  throw Error("unknown environment '" + name + "'; known: " + join(env_names()) +
              " (D4RL ids such as hopper-medium-v2 are accepted too)");
}

std::unique_ptr<Environment> make_env(const std::string& name) {
  const std::string env = resolve_env_name(name);
  if (env == "halfcheetah") return make_half_cheetah();
  if (env == "hopper") return make_hopper();
  return make_walker2d();
}

EnvSpec env_spec(const std::string& name) { return make_env(name)->spec(); }

}  // namespace edac::env
