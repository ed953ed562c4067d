#include "train/checkpoint.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text.h"
#include "env/environment.h"
#include "io/append_file.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "core/state_visitor.h"
#include "policy/actor_file.h"
#include "core/number_text.h"

namespace edac::train {
namespace fs = std::filesystem;

namespace {
// v2: the checksum covers the metadata too (io::state_checksum). v1 checkpoints (tensor data
// checksummed only) still resume, their metadata checked field by field.
const io::StateFormat kCheckpointFormat{"edac-checkpoint-v2", "edac-checkpoint-v1"};

// Whether the first `bytes` bytes of a TensorBoard file are whole records (8-byte length,
// 4-byte CRC, data, 4-byte CRC).
bool whole_records(const fs::path& file, long long bytes) {
  std::ifstream in(file, std::ios::binary);
  long long at = 0;
  while (at < bytes) {
    std::uint64_t length = 0;
    in.seekg(at);
    if (!in.read(reinterpret_cast<char*>(&length), sizeof length)) return false;
    if (length > static_cast<std::uint64_t>(bytes)) return false;
    at += 16 + static_cast<long long>(length);
  }
  return at == bytes;
}

// The run's appended files must hold at least what the checkpoint says they did, up to a row
// boundary and with one row per epoch, or resuming would cut history or pad the files.
void check_run_files(const std::string& path, const RunProgress& s) {
  const fs::path run_dir = fs::path(path).parent_path().parent_path();
  struct Appended {
    const char* name;
    long long bytes;
    long long rows;  // the rows that many bytes must hold; -1: not row-based
  };
  const long long csv_rows = s.epoch == 0 ? 0 : s.epoch + 1;  // with its header
  for (const Appended& f : {Appended{kMetricsJsonlFile, s.metrics_jsonl_bytes, s.epoch},
                            Appended{kMetricsCsvFile, s.metrics_csv_bytes, csv_rows},
                            Appended{kTimingFile, s.timing_bytes, s.epoch},
                            Appended{kEventsFile, s.events_bytes, -1}}) {
    const fs::path file = run_dir / f.name;
    std::error_code ec;
    const auto size = fs::exists(file, ec) ? static_cast<long long>(fs::file_size(file, ec)) : 0;
    std::string problem;
    if (f.bytes < 0) problem = "a negative length";
    else if (f.bytes > size) problem = "more bytes than the file holds (" + std::to_string(size) + ")";
    else if (f.rows >= 0 && io::rows_in_prefix(file.string(), f.bytes) != f.rows)
      problem = "not " + std::to_string(f.rows) + " whole rows (one per epoch done)";
    else if (f.rows < 0 && s.epoch > 0 && f.bytes == 0) problem = "none of the events of the epochs done";
    else if (f.rows < 0 && f.bytes > 0 && !whole_records(file, f.bytes)) problem = "not whole TensorBoard records";
    if (!problem.empty())
      throw Error(path + ": it records " + std::to_string(f.bytes) + " bytes of " + file.string() + ", " + problem +
                  "; the run's files were changed since, so it cannot resume from this checkpoint");
  }
}

// Fields that must agree with each other and with the config before anything is resumed.
void check_run_state(const std::string& path, const RunProgress& s, const TrainConfig& c, long long updates) {
  auto fail = [&](const std::string& what) { throw Error(path + ": " + what + " (the checkpoint was altered?)"); };
  if (s.epoch > c.num_epochs)
    throw FewerEpochsThanDone(path + ": this run has done " + std::to_string(s.epoch) + " epochs; num_epochs must be at least that (" +
                std::to_string(c.num_epochs) + " asked)");
  if (s.epoch < 0 || s.epoch > c.num_epochs)
    fail("run.epoch = " + std::to_string(s.epoch) + " is outside 0.." + std::to_string(c.num_epochs) + " (num_epochs)");
  if (s.update_in_epoch < 0 || s.update_in_epoch >= std::max(c.num_updates_on_epoch, 1))
    fail("run.update_in_epoch = " + std::to_string(s.update_in_epoch) + " is outside 0.." +
         std::to_string(c.num_updates_on_epoch - 1));
  if (updates != static_cast<long long>(s.epoch) * c.num_updates_on_epoch + s.update_in_epoch)
    fail("run.updates = " + std::to_string(updates) + " is not run.epoch × num_updates_on_epoch + run.update_in_epoch");
  if (s.best_epoch < 0 || s.best_epoch > s.epoch) fail("run.best_epoch = " + std::to_string(s.best_epoch) + " is not an epoch done");
  for (std::size_t i = 0; i < s.metric_sums.size(); ++i)
    if (!std::isfinite(s.metric_sums[i])) fail("run.metric_sums: '" + s.metric_names[i] + "' is not finite");
  if (updates > 0 && s.metric_names.empty()) fail("run.metric_sums is empty after " + std::to_string(updates) + " updates");
}

}  // namespace

nn::TanhGaussianActor<float> evaluation_actor(const algo::Learner& learner, const PreparedData& data) {
  if (data.obs_mean.empty()) return learner.actor();
  return nn::fold_input_normalization(learner.actor(), data.obs_mean.data(), data.obs_std.data());
}

void save_checkpoint(const std::string& path, algo::Learner& learner, const RunProgress& s, const TrainConfig& c,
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
  RunProgress copy = s;
  long long updates = learner.step();
  io::save_fields(f, "run", [&](StateVisitor& v) {
    copy.visit(v);
    v.counter("updates", updates);
  });
  if (std::isfinite(s.last_score)) f.metadata["normalized_score"] = format_number(s.last_score);
  io::write_state_file(path, f, kCheckpointFormat.current);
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
std::string load_checkpoint(const std::string& path, algo::Learner& learner, RunProgress& s, const TrainConfig& c,
                            const PreparedData& data) {
  io::CheckedStateFile f(path, kCheckpointFormat, "checkpoint");
  std::string note = check_checkpoint_config(f, path, c);
  if (f.meta("dataset_fingerprint") != data.fingerprint)
    throw Error(path + ": trained on a different dataset (fingerprint " + f.meta("dataset_fingerprint") + ", " +
                data.path + " gives " + data.fingerprint + ")" +
                (c.normalize_reward ? std::string("; with normalize_reward the reward scale is part of the data, and "
                                                  "edac builds from 2026-12-23 on take CORL's segment range "
                                                  "(docs/algorithms.md#cql): a run started before resumes with the "
                                                  "build that started it, or starts again")
                                    : std::string()));
  io::load_fields(f.file(), path, "learner", [&](StateVisitor& v) { learner.visit_state(v); });
  long long updates = 0;
  io::load_fields(f.file(), path, "run", [&](StateVisitor& v) {
    s.visit(v);
    v.counter("updates", updates);
  });
  if (learner.step() != updates) throw Error(path + ": update counters disagree");
  check_run_state(path, s, c, updates);
  check_run_files(path, s);
  if (f.legacy()) {
    if (!note.empty()) note += "\n";
    note += "note: " + path + " is a " + f.meta("format") +
            " checkpoint, whose checksum covers its tensors only; its fields were checked one by one, and the next "
            "checkpoint is written as " + kCheckpointFormat.current;
  }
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
    // 18 digits at most: a longer name (a typo, a copy) is no checkpoint edac wrote, and is left out.
    if (digits.empty() || digits.size() > 18 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) continue;
    out.emplace_back(std::stoll(digits), entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void RunProgress::visit(StateVisitor& v) {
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
      if (!item.is_array() || item.size() != 2) throw Error("metadata 'run.metric_sums' is malformed");
      metric_names.push_back(item.at(0).get<std::string>());
      metric_sums.push_back(io::bits_double(item.at(1).get<std::string>(), "run.metric_sums"));
    }
  } catch (const nlohmann::json::exception&) {
    throw Error("metadata 'run.metric_sums' is malformed");
  }
  if (std::set<std::string>(metric_names.begin(), metric_names.end()).size() != metric_names.size())
    throw Error("metadata 'run.metric_sums' names a metric twice");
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
