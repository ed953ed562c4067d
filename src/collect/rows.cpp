#include "collect/rows.h"

#include <fstream>

#include "core/error.h"

namespace edac::collect {
namespace fs = std::filesystem;

void prepare_output(const fs::path& path, bool is_dir, bool overwrite) {
  if (fs::exists(path)) {
    const bool non_empty = is_dir ? !fs::is_empty(path) : true;
    if (non_empty && !overwrite)
      throw Error(path.string() + " already exists; refusing to overwrite it (pass --overwrite to replace it)");
  }
  if (is_dir) fs::create_directories(path);
  else if (path.has_parent_path()) fs::create_directories(path.parent_path());
}

void mark(const env::StepResult& r, int steps_in_episode, int max_steps, bool& terminal, bool& timeout) {
  timeout = steps_in_episode >= max_steps || r.unstable;
  terminal = r.terminated && !timeout;
}

env::StepHook record_rows(data::DatasetBuilder& rows, int max_episode_steps) {
  return [&rows, max_episode_steps](const env::StepRecord& s) {
    bool terminal = false, timeout = false;
    mark(*s.result, s.t, max_episode_steps, terminal, timeout);
    rows.append(s.observation.data(), s.action.data(), s.result->reward, s.result->observation.data(), terminal, timeout,
                s.before->qpos.data(), s.before->qvel.data(), s.log_prob);
    return true;
  };
}

std::map<std::string, std::string> base_metadata(const std::string& env, const std::string& kind, std::uint64_t seed) {
  return {{"env", env}, {"kind", kind}, {"seed", std::to_string(seed)}, {"edac_version", EDAC_VERSION},
          {"version", "v2"}};
}


nlohmann::json read_summary(const fs::path& run) {
  const fs::path path = run / "collect.json";
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": missing (not a finished collect train directory?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": malformed: " + untagged_message(e));
  }
}

}  // namespace edac::collect
