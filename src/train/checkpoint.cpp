#include "train/checkpoint.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text.h"
#include "env/environment.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "policy/actor_file.h"
#include "core/number_text.h"

namespace edac::train {
namespace fs = std::filesystem;

namespace {
constexpr const char* kCheckpointFormat = "edac-checkpoint-v1";
}  // namespace

nn::TanhGaussianActor<float> evaluation_actor(const algo::Learner& learner, const PreparedData& data) {
  if (data.obs_mean.empty()) return learner.actor();
  return nn::fold_input_normalization(learner.actor(), data.obs_mean.data(), data.obs_std.data());
}

void save_checkpoint(const std::string& path, algo::Learner& learner, const RunState& s, const TrainConfig& c,
                     const PreparedData& data) {
  std::map<std::string, std::string> meta;
  meta["env"] = env::resolve_env_name(c.env_name);
  meta["task"] = c.env_name;
  meta["algorithm"] = c.algorithm;
  io::TensorFile f = policy::actor_tensors(evaluation_actor(learner, data), meta);
  io::save_learner_state(learner, f);
  f.metadata["format"] = kCheckpointFormat;
  f.metadata["edac_version"] = EDAC_VERSION;
  f.metadata["config"] = to_yaml(c);
  f.metadata["config_fingerprint"] = config_fingerprint(c);
  f.metadata["dataset_fingerprint"] = data.fingerprint;
  f.metadata["dataset"] = data.path;
  f.metadata["run.epoch"] = std::to_string(s.epoch);
  f.metadata["run.update_in_epoch"] = std::to_string(s.update_in_epoch);
  f.metadata["run.updates"] = std::to_string(learner.step());
  nlohmann::json sums = nlohmann::json::array();
  for (std::size_t i = 0; i < s.metric_names.size(); ++i) sums.push_back({s.metric_names[i], io::double_bits(s.metric_sums[i])});
  f.metadata["run.metric_sums"] = sums.dump();
  f.metadata["run.sampling_rng"] = io::rng_text(s.sampling_rng);
  f.metadata["run.has_eval"] = s.has_eval ? "1" : "0";
  f.metadata["run.last_score"] = io::double_bits(s.last_score);
  f.metadata["run.last_return"] = io::double_bits(s.last_return);
  f.metadata["run.best_score"] = io::double_bits(s.best_score);
  f.metadata["run.best_return"] = io::double_bits(s.best_return);
  f.metadata["run.best_epoch"] = std::to_string(s.best_epoch);
  f.metadata["run.metrics_jsonl_bytes"] = std::to_string(s.metrics_jsonl_bytes);
  f.metadata["run.metrics_csv_bytes"] = std::to_string(s.metrics_csv_bytes);
  f.metadata["run.timing_bytes"] = std::to_string(s.timing_bytes);
  f.metadata["run.events_bytes"] = std::to_string(s.events_bytes);
  f.metadata["run.wall_s"] = io::double_bits(s.wall_s);
  if (std::isfinite(s.last_score)) f.metadata["normalized_score"] = format_number(s.last_score);
  f.metadata["checksum"] = io::hex64(io::tensor_checksum(f));
  io::write_safetensors(path, f);
}

// Checks that a checkpoint was written by the run's config. The fingerprint decides when it
// matches; when not, the config saved in the checkpoint is compared key by key, since another
// edac build may fingerprint the same config differently. Returns a note for that case.
std::string check_checkpoint_config(const io::CheckedStateFile& f, const std::string& path, const TrainConfig& c) {
  if (f.meta("config_fingerprint") == config_fingerprint(c)) return {};
  TrainConfig written;
  std::vector<std::string> notes;
  try {
    apply_yaml(written, f.meta("config"), path + " (its saved config)", notes);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + "; resume it with the edac that wrote it (version " + f.meta("edac_version") +
                ")");
  }
  const std::vector<std::string> differences = config_differences(written, c);
  if (!differences.empty())
    throw Error(path + ": written by a different config than the run's config.yaml (checkpoint vs config.yaml: " +
                join(differences) + "); was config.yaml edited?");
  return "note: " + path + " was fingerprinted by another edac build (version " + f.meta("edac_version") +
         "); its saved config equals config.yaml, so the run continues (bit-identical only if the learners' code is "
         "the same)";
}

// Reads and checks a checkpoint: format, checksum, fingerprints. Fills the learner and state.
// Returns a note for the user, or empty.
std::string load_checkpoint(const std::string& path, algo::Learner& learner, RunState& s, const TrainConfig& c,
                            const PreparedData& data) {
  io::CheckedStateFile f(path, kCheckpointFormat, "checkpoint");
  const std::string note = check_checkpoint_config(f, path, c);
  if (f.meta("dataset_fingerprint") != data.fingerprint)
    throw Error(path + ": trained on a different dataset (fingerprint " + f.meta("dataset_fingerprint") + ", " +
                data.path + " gives " + data.fingerprint + ")");
  io::load_learner_state(learner, f.file(), path);
  s.epoch = static_cast<int>(f.integer("run.epoch"));
  s.update_in_epoch = static_cast<int>(f.integer("run.update_in_epoch"));
  s.metric_names.clear();
  s.metric_sums.clear();
  try {
    for (const auto& item : nlohmann::json::parse(f.meta("run.metric_sums"))) {
      s.metric_names.push_back(item.at(0).get<std::string>());
      s.metric_sums.push_back(io::bits_double(item.at(1).get<std::string>(), path));
    }
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": metadata 'run.metric_sums' is malformed");
  }
  s.sampling_rng = f.rng("run.sampling_rng");
  s.has_eval = f.meta("run.has_eval") == "1";
  s.last_score = f.bits("run.last_score");
  s.last_return = f.bits("run.last_return");
  s.best_score = f.bits("run.best_score");
  s.best_return = f.bits("run.best_return");
  s.best_epoch = static_cast<int>(f.integer("run.best_epoch"));
  s.metrics_jsonl_bytes = f.integer("run.metrics_jsonl_bytes");
  s.metrics_csv_bytes = f.integer("run.metrics_csv_bytes");
  s.timing_bytes = f.integer("run.timing_bytes");
  s.events_bytes = f.integer("run.events_bytes");
  s.wall_s = f.bits("run.wall_s");
  if (learner.step() != f.integer("run.updates")) throw Error(path + ": update counters disagree");
  return note;
}

std::vector<std::pair<long long, std::string>> step_checkpoints(const std::string& run_dir) {
  std::vector<std::pair<long long, std::string>> out;
  const fs::path dir = fs::path(run_dir) / "checkpoints";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("step_", 0) != 0 || entry.path().extension() != ".safetensors") continue;
    const std::string digits = name.substr(5, name.size() - 5 - std::string(".safetensors").size());
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) continue;
    out.emplace_back(std::stoll(digits), entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string step_checkpoint_name(long long updates) {
  char name[64];
  std::snprintf(name, sizeof name, "step_%09lld.safetensors", updates);
  return name;
}

std::string newest_checkpoint(const std::string& run_dir) {
  const auto all = step_checkpoints(run_dir);
  return all.empty() ? std::string() : all.back().second;
}

}  // namespace edac::train
