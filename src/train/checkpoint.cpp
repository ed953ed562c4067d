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
#include "core/state_visitor.h"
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
  io::save_fields(f, "learner", [&](StateVisitor& v) { learner.visit_state(v); });
  f.metadata["config"] = to_yaml(c);
  f.metadata["config_fingerprint"] = config_fingerprint(c);
  f.metadata["dataset_fingerprint"] = data.fingerprint;
  f.metadata["dataset"] = data.path;
  RunState copy = s;
  long long updates = learner.step();
  io::save_fields(f, "run", [&](StateVisitor& v) {
    copy.visit(v);
    v.counter("updates", updates);
  });
  if (std::isfinite(s.last_score)) f.metadata["normalized_score"] = format_number(s.last_score);
  io::write_state_file(path, f, kCheckpointFormat);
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
  io::load_fields(f.file(), path, "learner", [&](StateVisitor& v) { learner.visit_state(v); });
  long long updates = 0;
  io::load_fields(f.file(), path, "run", [&](StateVisitor& v) {
    s.visit(v);
    v.counter("updates", updates);
  });
  if (learner.step() != updates) throw Error(path + ": update counters disagree");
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

void RunState::visit(StateVisitor& v) {
  visit_integer(v, "epoch", epoch);
  visit_integer(v, "update_in_epoch", update_in_epoch);
  // The per-epoch sums as [[name, bits], ...], the names in the learner's order.
  nlohmann::json sums = nlohmann::json::array();
  for (std::size_t i = 0; i < metric_names.size(); ++i) sums.push_back({metric_names[i], io::double_bits(metric_sums[i])});
  std::string sums_text = sums.dump();
  v.text("metric_sums", sums_text);
  metric_names.clear();
  metric_sums.clear();
  try {
    for (const auto& item : nlohmann::json::parse(sums_text)) {
      metric_names.push_back(item.at(0).get<std::string>());
      metric_sums.push_back(io::bits_double(item.at(1).get<std::string>(), "run.metric_sums"));
    }
  } catch (const nlohmann::json::exception&) {
    throw Error("metadata 'run.metric_sums' is malformed");
  }
  v.rng("sampling_rng", sampling_rng);
  v.flag("has_eval", has_eval);
  v.real("last_score", last_score);
  v.real("last_return", last_return);
  v.real("best_score", best_score);
  v.real("best_return", best_return);
  visit_integer(v, "best_epoch", best_epoch);
  v.counter("metrics_jsonl_bytes", metrics_jsonl_bytes);
  v.counter("metrics_csv_bytes", metrics_csv_bytes);
  v.counter("timing_bytes", timing_bytes);
  v.counter("events_bytes", events_bytes);
  v.real("wall_s", wall_s);
}

std::string newest_checkpoint(const std::string& run_dir) {
  const auto all = step_checkpoints(run_dir);
  return all.empty() ? std::string() : all.back().second;
}

}  // namespace edac::train
