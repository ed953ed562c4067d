#include "train/resolve.h"

namespace edac::train {

ResolvedConfig resolve_new_run(const ConfigSources& sources, const std::function<void(const std::string&)>& on_note) {
  ResolvedConfig r;
  if (!sources.preset.empty())
    apply_yaml(r.config, preset_text(sources.preset), "preset " + sources.preset, r.notes, &r.origins);
  if (!sources.config_file.empty()) apply_yaml_file(r.config, sources.config_file, r.notes, &r.origins);
  for (const auto& [key, value] : sources.overrides) apply_override(r.config, key, value, r.notes, &r.origins);
  if (on_note)
    for (const auto& note : r.notes) on_note(note);
  validate(r.config, r.origins);
  return r;
}

}  // namespace edac::train
