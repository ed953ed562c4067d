#include "train/resolve.h"

#include <algorithm>
#include <filesystem>

#include "algo/registry.h"
#include "core/error.h"

namespace edac::train {

ResolvedConfig resolve_new_run(const ConfigSources& sources, const std::function<void(const std::string&)>& on_note) {
  ResolvedConfig r;
  StepCounts steps;  // resolved against the num_updates_on_epoch of all sources together
  if (!sources.preset.empty())
    apply_yaml(r.config, preset_text(sources.preset), "preset " + sources.preset, r.notes, &r.origins, &steps);
  if (!sources.config_file.empty()) apply_yaml_file(r.config, sources.config_file, r.notes, &r.origins, &steps);
  for (const auto& [key, value] : sources.overrides)
    apply_override(r.config, key, value, r.notes, &r.origins, &steps);
  resolve_step_counts(r.config, steps, &r.origins);
  // A learner key the chosen learner does not read (num_critics for cql): set, but with no effect.
  // Presets are left out: they carry CORL's files' keys as they are (BC's discount and tau).
  const auto learners = algo::learner_names();
  if (std::find(learners.begin(), learners.end(), r.config.algorithm) != learners.end()) {
    const std::vector<std::string>& read = algo::find_learner(r.config.algorithm).keys;
    for (const auto& key : algo::learner_keys())
      if (const auto o = r.origins.find(key.name);
          o != r.origins.end() && o->second.rfind("preset ", 0) != 0 &&
          std::find(read.begin(), read.end(), key.name) == read.end())
        r.notes.push_back(o->second + ": '" + key.name + "' accepted and not used (" + r.config.algorithm +
                          " does not read it)");
  }
  if (!r.config.normalize_reward && (r.config.reward_scale != 1.0 || r.config.reward_bias != 0.0))
    r.notes.push_back("reward_scale and reward_bias accepted and not used: as in CORL, they are part of normalize_reward, "
                      "which is off");
  if (on_note)
    for (const auto& note : r.notes) on_note(note);
  validate(r.config, r.origins);
  return r;
}

ResumedConfig resolve_resume(const std::string& run_dir,
                             const std::vector<std::pair<std::string, std::string>>& overrides) {
  const std::string config_path = (std::filesystem::path(run_dir) / "config.yaml").string();
  std::error_code ec;
  if (!std::filesystem::exists(config_path, ec)) throw Error(run_dir + ": not a run directory (no config.yaml)");
  ResumedConfig r;
  TrainConfig& c = r.config;
  std::vector<std::string> notes;
  ConfigOrigins origins;
  apply_yaml_file(c, config_path, notes, &origins);
  const std::string fingerprint = config_fingerprint(c);
  for (const auto& [key, value] : overrides) {
    std::string k = key;
    std::replace(k.begin(), k.end(), '-', '_');
    // Where the dataset is may change (a moved file, another machine's path): the checkpoint's
    // dataset fingerprint checks that it is the same data.
    if (!may_change_on_resume(k))
      throw Error("--" + key + ": cannot be changed on --resume (only threads, eval_envs, progress, keep_checkpoints, "
                  "num_epochs, and dataset or data_dir for the same data moved, can); start a new run for other settings");
    std::string v = value;
    if ((k == "dataset" || k == "data_dir") && !v.empty() && std::filesystem::path(v).is_relative())
      v = std::filesystem::absolute(v).lexically_normal().string();  // stored absolute, as a new run's
    apply_override(c, k, v, notes, &origins);
    r.changed_by_overrides = true;
  }
  validate(c, origins);
  if (config_fingerprint(c) != fingerprint) throw Error("internal: resume overrides changed the fingerprint");
  c.run_dir = run_dir;
  return r;
}

}  // namespace edac::train
