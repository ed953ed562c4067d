// Where a run's config comes from, in one place: a new run's from its sources (defaults, then a
// preset, then a YAML file, then key/value overrides), a resumed run's from its run directory's
// config.yaml with the few overrides a resume allows; both validated where it is still known
// which line or flag set each key.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "train/config.h"

namespace edac::train {

struct ConfigSources {
  std::string preset;       // a built-in preset name ("edac/hopper-medium"); empty: none
  std::string config_file;  // a YAML file; empty: none
  std::vector<std::pair<std::string, std::string>> overrides;  // (key, value), applied last, in order
};

struct ResolvedConfig {
  TrainConfig config;     // validated; resolve_defaults not yet applied (train() does that)
  ConfigOrigins origins;  // where each key that is not at its default was set
  std::vector<std::string> notes;  // accepted-but-unused keys and the like
};

// Applies the sources in order and validates. `on_note`, if given, gets each note once all
// sources are applied but before validation, so that a note (say, about an ignored key) is
// still seen when validation then fails. Throws edac::Error pointing at the source to fix.
ResolvedConfig resolve_new_run(const ConfigSources& sources,
                               const std::function<void(const std::string&)>& on_note = {});

struct ResumedConfig {
  TrainConfig config;           // config.yaml with the overrides, validated; run_dir set
  bool changed_by_overrides = false;  // config.yaml is rewritten once the checkpoint is known good
};

// config.yaml of `run_dir` with `overrides`, which may change only what does not change
// results (threads, eval_envs, progress, keep_checkpoints), num_epochs (to extend a run), and
// dataset or data_dir (the same data moved: the checkpoint's dataset fingerprint checks it).
ResumedConfig resolve_resume(const std::string& run_dir,
                             const std::vector<std::pair<std::string, std::string>>& overrides);

}  // namespace edac::train
