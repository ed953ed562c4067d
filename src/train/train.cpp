#include "train/train.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "algo/registry.h"
#include "core/error.h"
#include "core/text.h"
#include "core/thread_pool.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "env/environment.h"
#include "nn/gemm.h"
#include "collect/collect.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "io/run_lock.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "io/tensorboard.h"

namespace edac::train {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCheckpointFormat = "edac-checkpoint-v1";
constexpr const char* kEventsFile = "events.out.tfevents.edac";

std::string home_dir() {
  const char* home = std::getenv("HOME");
  return home && *home ? home : ".";
}

std::string format_number(double v) { return nlohmann::json(v).dump(); }

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long long s = static_cast<long long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%lldm%02llds", s / 60, s % 60);
  return buf;
}

// ---------------------------------------------------------------------------------------
// The dataset: read, validated against the env, converted to D4RL's transition set, with
// CORL's reward and observation normalisations.

struct PreparedData {
  std::string path;
  data::TransitionSet transitions;
  std::vector<float> obs_mean, obs_std;  // empty unless normalize
  std::string fingerprint;
};

PreparedData prepare_data(const TrainConfig& c, const env::EnvSpec& spec) {
  PreparedData p;
  p.path = resolve_dataset_path(c);
  const data::D4rlDataset ds = data::read_dataset(p.path);
  if (!ds.env.empty()) {
    std::string dataset_env;
    try {
      dataset_env = env::resolve_env_name(ds.env);
    } catch (const Error&) {
      dataset_env.clear();
    }
    if (!dataset_env.empty() && dataset_env != spec.name)
      throw Error(p.path + ": this is a " + dataset_env + " dataset, but env_name '" + c.env_name + "' evaluates " +
                  spec.name);
  }
  try {
    data::validate(ds, data::ExpectedDims{spec.obs_dim, spec.act_dim, 0, 0}, c.max_action);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (env " + spec.name + ": " + std::to_string(spec.obs_dim) +
                "-d observations, " + std::to_string(spec.act_dim) + "-d actions)");
  }
  p.transitions = data::training_transitions(ds, spec.max_episode_steps);
  data::TransitionSet& t = p.transitions;
  if (t.size < c.batch_size)
    throw Error(p.path + ": " + std::to_string(t.size) + " transitions, fewer than batch_size " +
                std::to_string(c.batch_size));
  if (c.buffer_size > 0 && t.size > c.buffer_size)
    throw Error(p.path + ": " + std::to_string(t.size) + " transitions do not fit buffer_size " +
                std::to_string(c.buffer_size) + " (raise buffer_size or set it to 0)");

  if (c.normalize_reward) {
    // CORL's modify_reward for MuJoCo: r · 1000 / (max − min episode return).
    const data::ReturnStats stats = data::return_stats(data::split_episodes(ds));
    const double range = stats.max - stats.min;
    if (stats.episodes < 1 || !(range > 0))
      throw Error(p.path + ": normalize_reward needs complete episodes with different returns");
    const double scale = spec.max_episode_steps / range;
    for (auto& r : t.rewards) r = static_cast<float>(r * scale);
  }
  if (c.reward_scale != 1.0 || c.reward_bias != 0.0)
    for (auto& r : t.rewards) r = static_cast<float>(r * c.reward_scale + c.reward_bias);

  if (c.normalize) {
    // CORL: mean and std of the dataset's observations, std + 1e-3.
    const int O = t.obs_dim;
    std::vector<double> sum(O, 0.0), sq(O, 0.0);
    for (std::int64_t i = 0; i < t.size; ++i)
      for (int k = 0; k < O; ++k) sum[k] += t.observations[static_cast<std::size_t>(i) * O + k];
    p.obs_mean.resize(O);
    p.obs_std.resize(O);
    for (int k = 0; k < O; ++k) p.obs_mean[k] = static_cast<float>(sum[k] / t.size);
    for (std::int64_t i = 0; i < t.size; ++i)
      for (int k = 0; k < O; ++k) {
        const double d = t.observations[static_cast<std::size_t>(i) * O + k] - p.obs_mean[k];
        sq[k] += d * d;
      }
    for (int k = 0; k < O; ++k) p.obs_std[k] = static_cast<float>(std::sqrt(sq[k] / t.size) + 1e-3);
    auto apply = [&](std::vector<float>& x) {
      for (std::size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - p.obs_mean[i % O]) / p.obs_std[i % O];
    };
    apply(t.observations);
    apply(t.next_observations);
  }

  io::Hasher h;
  h.add(t.observations);
  h.add(t.actions);
  h.add(t.rewards);
  h.add(t.next_observations);
  h.add(t.terminals);
  p.fingerprint = io::hex64(h.value()) + "-" + std::to_string(t.size);
  return p;
}

// Physical memory, or the cgroup's limit when lower (a container, a cluster job).
double available_memory_bytes() {
  double bytes = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
  std::ifstream limit("/sys/fs/cgroup/memory.max");
  double cgroup = 0;
  if (limit >> cgroup && cgroup > 0) bytes = std::min(bytes, cgroup);  // "max" (no limit) does not parse
  return bytes;
}

std::string format_gib(double bytes) {
  char text[64];
  std::snprintf(text, sizeof text, "%.1f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  return text;
}

algo::LearnerContext learner_context(const TrainConfig& c, const env::EnvSpec& spec) {
  return {spec.obs_dim, spec.act_dim, static_cast<std::uint64_t>(c.train_seed)};
}

// A config no machine can hold is refused with its size, before the run directory is made,
// rather than failing in an allocation (or being killed by the kernel) later.
void check_memory(const TrainConfig& c, const env::EnvSpec& spec) {
  const double needed = algo::find_learner(c.algorithm).estimated_bytes(c, learner_context(c, spec));
  const double available = available_memory_bytes();
  if (needed > available)
    throw Error("config: " + c.algorithm + " with num_critics " + std::to_string(c.num_critics) + ", hidden_dim " +
                std::to_string(c.hidden_dim) + " and batch_size " + std::to_string(c.batch_size) + " needs about " +
                format_gib(needed) + " of memory; this machine has " + format_gib(available) +
                " (lower num_critics, hidden_dim or batch_size)");
}

// ---------------------------------------------------------------------------------------
// Checkpoints: the learner's state under "learner.*", the evaluation actor (observation
// normalisation folded in) under the actor file's names, and the run's counters, streams and
// file offsets in the metadata, with a checksum over all tensor data.

struct RunState {
  int epoch = 0;             // completed epochs
  int update_in_epoch = 0;   // updates done in the current epoch
  std::vector<std::string> metric_names;
  std::vector<double> metric_sums;  // over the current epoch
  Rng sampling_rng;
  bool has_eval = false;
  double last_score = NAN, last_return = NAN;
  double best_score = -INFINITY, best_return = NAN;
  int best_epoch = 0;
  long long metrics_jsonl_bytes = 0, metrics_csv_bytes = 0, timing_bytes = 0, events_bytes = 0;
  double wall_s = 0;
};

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

// A file we append rows to, cut back to `bytes` on resume.
class AppendFile {
 public:
  AppendFile(const std::string& path, long long truncate_to) : path_(path) {
    std::error_code ec;
    if (truncate_to >= 0 && fs::exists(path, ec)) {
      fs::resize_file(path, static_cast<std::uintmax_t>(truncate_to), ec);
      if (ec) throw Error("cannot truncate '" + path + "': " + ec.message());
    }
    file_ = std::fopen(path.c_str(), "ab");
    if (!file_) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  }
  ~AppendFile() {
    if (file_) std::fclose(file_);
  }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  void write(const std::string& text) {
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size())
      throw Error("cannot write '" + path_ + "': " + std::strerror(errno));
  }
  long long sync() {
    if (std::fflush(file_) != 0 || ::fsync(fileno(file_)) != 0)
      throw Error("cannot write '" + path_ + "': " + std::strerror(errno));
    return static_cast<long long>(std::ftell(file_));
  }
  long long size() { return static_cast<long long>(std::ftell(file_)); }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

// The progress display: a bar redrawn in place on a terminal, or a line per epoch.
class Progress {
 public:
  Progress(const std::string& mode, const TrainHooks& hooks) : hooks_(hooks) {
    bar_ = mode == "bar" || (mode == "auto" && ::isatty(2));
    quiet_ = mode == "none";
  }
  void update(long long done, long long total, double rate, double score) {
    if (!bar_ || quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(200) && done < total) return;
    last_ = now;
    const int width = 30;
    const int filled = total > 0 ? static_cast<int>(width * static_cast<double>(done) / total) : 0;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    char line[256];
    std::snprintf(line, sizeof line, "\r[%s] %lld/%lld updates  %.1f upd/s  ETA %s%s", bar.c_str(), done, total, rate,
                  format_duration(rate > 0 ? (total - done) / rate : NAN).c_str(),
                  std::isfinite(score) ? ("  score " + format_fixed(score)).c_str() : "");
    std::fprintf(stderr, "%s\x1b[K", line);
    std::fflush(stderr);
    drawn_ = true;
  }
  void line(const std::string& text) {
    if (quiet_) return;
    if (drawn_) std::fprintf(stderr, "\r\x1b[K");
    if (hooks_.message) hooks_.message(text);
    drawn_ = false;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }
  bool bar() const { return bar_; }

 private:
  static std::string format_fixed(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
  }
  const TrainHooks& hooks_;
  bool bar_ = false, quiet_ = false, drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

void write_summary(const std::string& run_dir, const TrainConfig& c, const RunState& s, long long updates,
                   const std::string& status, const std::string& dataset) {
  auto number_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j{{"status", status},
                   {"algorithm", c.algorithm},
                   {"env_name", c.env_name},
                   {"dataset", dataset},
                   {"train_seed", c.train_seed},
                   {"epochs", s.epoch},
                   {"num_epochs", c.num_epochs},
                   {"updates", updates},
                   {"last", {{"normalized_score", number_or_null(s.last_score)}, {"return", number_or_null(s.last_return)}}},
                   {"best",
                    {{"normalized_score", number_or_null(s.best_score)},
                     {"return", number_or_null(s.best_return)},
                     {"epoch", s.best_epoch}}},
                   {"wall_s", s.wall_s}};
  io::write_file_atomically((fs::path(run_dir) / "summary.json").string(), j.dump(2) + "\n");
}

std::string default_run_dir(const TrainConfig& c) {
  const data::DatasetName n = data::parse_dataset_name(c.env_name);
  const std::string task = n.env.empty() ? c.env_name : n.env + (n.kind.empty() ? "" : "-" + n.kind);
  return "runs/" + c.algorithm + "-" + task + "-seed" + std::to_string(c.train_seed);
}

// The loop shared by new and resumed runs.
TrainResult run_loop(const TrainConfig& c, PreparedData data, const std::string& run_dir, bool resuming,
                     bool rewrite_config, const TrainHooks& hooks) {
  const env::EnvSpec spec = env::env_spec(c.env_name);
  const int threads = c.threads > 0 ? c.threads : available_cores();
  const int eval_envs = c.eval_envs > 0 ? c.eval_envs : threads;
  ThreadPool pool(threads, nn::init_kernel_thread);
  std::unique_ptr<algo::Learner> learner = algo::find_learner(c.algorithm).make(c, learner_context(c, spec), pool);
  const std::int64_t transitions = data.transitions.size;
  data::ReplayBuffer buffer(std::move(data.transitions));  // the only copy from here on

  RunState s;
  s.sampling_rng = Rng(static_cast<std::uint64_t>(c.train_seed), "sampling");
  const fs::path dir(run_dir);
  fs::create_directories(dir / "checkpoints");
  std::string resume_note;
  if (resuming) {
    io::remove_temporary_files((dir / "checkpoints").string());
    const auto checkpoints = step_checkpoints(run_dir);
    if (checkpoints.empty())
      throw Error(run_dir + ": no checkpoint to resume from (start a new run with --overwrite)");
    resume_note = load_checkpoint(checkpoints.back().second, *learner, s, c, data);
    // Only now that the checkpoint is known good may the run's files change.
    if (rewrite_config) io::write_file_atomically((dir / "config.yaml").string(), to_yaml(c));
  }
  const long long total_updates = static_cast<long long>(c.num_epochs) * c.num_updates_on_epoch;
  if (resuming && learner->step() > total_updates)
    throw Error(run_dir + ": the checkpoint is at update " + std::to_string(learner->step()) +
                ", beyond num_epochs × num_updates_on_epoch = " + std::to_string(total_updates));

  AppendFile metrics_jsonl((dir / "metrics.jsonl").string(), resuming ? s.metrics_jsonl_bytes : 0);
  AppendFile metrics_csv((dir / "metrics.csv").string(), resuming ? s.metrics_csv_bytes : 0);
  AppendFile timing((dir / "timing.jsonl").string(), resuming ? s.timing_bytes : 0);
  io::EventWriter events((dir / kEventsFile).string(), resuming ? s.events_bytes : 0);

  Progress progress(c.progress, hooks);
  progress.line("edac train: " + c.algorithm + " on " + c.env_name + " (" + std::to_string(transitions) +
                " transitions from " + data.path + "), " + std::to_string(c.num_epochs) + " epochs × " +
                std::to_string(c.num_updates_on_epoch) + " updates, " + std::to_string(threads) + " threads; run " +
                run_dir);
  if (resuming)
    progress.line("resumed at update " + std::to_string(learner->step()) + " (epoch " + std::to_string(s.epoch) + ")");
  if (!resume_note.empty() && hooks.message) hooks.message(resume_note);  // shown even with progress none

  data::SampledBatch batch;
  const auto run_start = std::chrono::steady_clock::now();
  const double wall_before = s.wall_s;
  auto elapsed = [&] { return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count(); };
  const long long updates_at_start = learner->step();
  std::string status = "finished";
  auto epoch_start = std::chrono::steady_clock::now();
  long long epoch_start_updates = learner->step();

  // Flushes every appended file (their lengths go into the checkpoint), then writes it.
  auto write_checkpoint = [&](const std::string& file_name) {
    s.metrics_jsonl_bytes = metrics_jsonl.sync();
    s.metrics_csv_bytes = metrics_csv.sync();
    s.timing_bytes = timing.sync();
    s.events_bytes = events.sync();
    s.wall_s = elapsed();
    save_checkpoint((dir / "checkpoints" / file_name).string(), *learner, s, c, data);
  };
  // A step checkpoint, keeping only the newest keep_checkpoints.
  auto checkpoint = [&] {
    char name[64];
    std::snprintf(name, sizeof name, "step_%09lld.safetensors", learner->step());
    write_checkpoint(name);
    auto all = step_checkpoints(run_dir);
    for (std::size_t i = 0; i + c.keep_checkpoints < all.size(); ++i) fs::remove(all[i].second);
  };

  while (s.epoch < c.num_epochs) {
    for (; s.update_in_epoch < c.num_updates_on_epoch; ++s.update_in_epoch) {
      if (hooks.stop_requested && hooks.stop_requested()) {
        status = "interrupted";
        break;
      }
      buffer.sample(s.sampling_rng, c.batch_size, batch);
      const algo::Batch<float> b{batch.observations, batch.actions, batch.rewards, batch.next_observations,
                                 batch.terminals};
      algo::UpdateMetrics m;
      try {
        m = learner->update(b);
      } catch (const NonFiniteError& e) {
        // The parameters are as before this update; the run directory says what happened.
        write_summary(run_dir, c, s, learner->step(), "failed", data.path);
        const std::string newest = newest_checkpoint(run_dir);
        throw Error(std::string(e.what()) + "; the run stopped (summary.json: failed)" +
                    (newest.empty() ? "" : "; its newest checkpoint is " + newest));
      }
      if (s.metric_names.empty()) {
        for (const auto& [name, v] : m) s.metric_names.push_back(name);
        s.metric_sums.assign(m.size(), 0.0);
      }
      for (std::size_t i = 0; i < m.size(); ++i) s.metric_sums[i] += m[i].second;
      const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
      progress.update(learner->step(), total_updates, (learner->step() - updates_at_start) / std::max(run_s, 1e-9),
                      s.last_score);
    }
    if (status == "interrupted") break;

    // End of an epoch: means, evaluation, rows, checkpoints.
    ++s.epoch;
    const long long updates = learner->step();
    const double epoch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    const double rate = (updates - epoch_start_updates) / std::max(epoch_s, 1e-9);
    nlohmann::ordered_json row;
    row["epoch"] = s.epoch;
    row["updates"] = updates;
    for (std::size_t i = 0; i < s.metric_names.size(); ++i) row[s.metric_names[i]] = s.metric_sums[i] / c.num_updates_on_epoch;
    const bool evaluate = c.eval_episodes > 0 && (s.epoch % c.eval_every == 0 || s.epoch == c.num_epochs);
    bool new_best = false;
    if (evaluate) {
      const env::EvaluationResult r = eval::evaluate_actor(evaluation_actor(*learner, data), spec.name, c.eval_episodes,
                                                     static_cast<std::uint64_t>(c.eval_seed), eval_envs);
      row["eval_return"] = r.mean_return;
      row["eval_return_std"] = r.std_return;
      row["normalized_score"] = r.mean_normalized_score;
      row["normalized_score_std"] = r.std_normalized_score;
      row["eval_length"] = r.mean_length;
      s.has_eval = true;
      s.last_score = r.mean_normalized_score;
      s.last_return = r.mean_return;
      if (r.mean_normalized_score > s.best_score) {
        s.best_score = r.mean_normalized_score;
        s.best_return = r.mean_return;
        s.best_epoch = s.epoch;
        new_best = true;
      }
    }
    metrics_jsonl.write(row.dump() + "\n");
    if (metrics_csv.size() == 0) {
      std::string header = "epoch,updates";
      for (const auto& n : s.metric_names) {
        header += ',';
        header += n;
      }
      header += ",eval_return,eval_return_std,normalized_score,normalized_score_std,eval_length\n";
      metrics_csv.write(header);
    }
    std::string csv = std::to_string(s.epoch) + "," + std::to_string(updates);
    for (std::size_t i = 0; i < s.metric_names.size(); ++i) {
      csv += ',';
      csv += format_number(row[s.metric_names[i]].get<double>());
    }
    for (const char* key : {"eval_return", "eval_return_std", "normalized_score", "normalized_score_std", "eval_length"}) {
      csv += ',';
      if (row.contains(key)) csv += format_number(row[key].get<double>());
    }
    metrics_csv.write(csv + "\n");
    const double wall = elapsed();
    const double now_epoch_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    for (std::size_t i = 0; i < s.metric_names.size(); ++i)
      events.scalar("train/" + s.metric_names[i], updates, row[s.metric_names[i]].get<double>(), now_epoch_s);
    if (evaluate) {
      events.scalar("eval/return", updates, row["eval_return"].get<double>(), now_epoch_s);
      events.scalar("eval/normalized_score", updates, row["normalized_score"].get<double>(), now_epoch_s);
    }
    events.scalar("perf/updates_per_s", updates, rate, now_epoch_s);
    timing.write(nlohmann::json{{"epoch", s.epoch}, {"updates", updates}, {"updates_per_s", rate}, {"wall_s", wall}}.dump() +
                 "\n");

    std::string text = "epoch " + std::to_string(s.epoch) + "/" + std::to_string(c.num_epochs) + "  " +
                       std::to_string(updates) + " updates  " + format_number(std::round(rate * 10) / 10) + " upd/s";
    if (evaluate) {
      char b[96];
      std::snprintf(b, sizeof b, "  return %.1f  normalized %.1f (best %.1f)", s.last_return, s.last_score, s.best_score);
      text += b;
    }
    if (evaluate || !progress.bar()) progress.line(text + "  ETA " + format_duration((total_updates - updates) / std::max(rate, 1e-9)));

    s.update_in_epoch = 0;
    s.metric_sums.assign(s.metric_sums.size(), 0.0);
    if (new_best) write_checkpoint("best.safetensors");
    if (s.epoch % c.checkpoint_every == 0 || s.epoch == c.num_epochs) checkpoint();
    if (evaluate || s.epoch == c.num_epochs) write_summary(run_dir, c, s, updates, s.epoch == c.num_epochs ? "finished" : "running", data.path);
    epoch_start = std::chrono::steady_clock::now();
    epoch_start_updates = updates;
  }
  progress.finish();
  if (status == "interrupted") {
    checkpoint();
    write_summary(run_dir, c, s, learner->step(), "interrupted", data.path);
    progress.line("interrupted at update " + std::to_string(learner->step()) + "; checkpoint written. Continue with: edac train --resume " + run_dir);
  } else {
    write_summary(run_dir, c, s, learner->step(), "finished", data.path);
  }

  TrainResult result;
  result.run_dir = run_dir;
  result.status = status;
  result.updates = learner->step();
  result.epochs = s.epoch;
  result.last_score = s.last_score;
  result.last_return = s.last_return;
  result.best_score = s.best_score;
  result.best_return = s.best_return;
  result.best_epoch = s.best_epoch;
  result.wall_s = elapsed();
  result.dataset_path = data.path;
  return result;
}

}  // namespace

std::string resolve_dataset_path(const TrainConfig& c) {
  std::error_code ec;
  if (!c.dataset.empty()) {
    if (!fs::exists(c.dataset, ec)) throw Error("dataset '" + c.dataset + "' does not exist");
    return c.dataset;
  }
  const data::DatasetName n = data::parse_dataset_name(c.env_name);
  if (n.env.empty() || n.kind.empty())
    throw Error("env_name '" + c.env_name + "' is not a D4RL task such as hopper-medium-v2; set dataset to a file");
  std::string kind_underscored = n.kind;
  std::replace(kind_underscored.begin(), kind_underscored.end(), '-', '_');
  const std::string version = n.version.empty() ? "v2" : n.version;
  // D4RL's file names (hopper_medium_replay-v2.hdf5), then ours (hopper-medium-replay.hdf5).
  const std::vector<std::string> names = {n.env + "_" + kind_underscored + "-" + version + ".hdf5",
                                          n.env + "-" + n.kind + "-" + version + ".hdf5",
                                          n.env + "-" + n.kind + ".hdf5"};
  std::vector<std::string> dirs;
  if (!c.data_dir.empty())
    dirs.push_back(c.data_dir);
  else
    dirs = {home_dir() + "/.d4rl/datasets", home_dir() + "/.edac/datasets"};
  std::string searched;
  for (const auto& d : dirs)
    for (const auto& name : names) {
      const fs::path p = fs::path(d) / name;
      if (fs::exists(p, ec)) return p.string();
      searched += "\n  " + p.string();
    }
  const auto& kinds = data::dataset_kinds();
  if (std::find(kinds.begin(), kinds.end(), n.kind) == kinds.end()) {
    // A typo: no collect command makes this kind, so say which kinds exist.
    const std::string near = nearest(n.kind, kinds);
    throw Error("no dataset for " + c.env_name + "; looked for:" + searched + "\n'" + n.kind +
                "' is not a D4RL dataset kind" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (kinds: " +
                join(kinds) + ")");
  }
  const std::string out_dir = c.data_dir.empty() ? "~/.edac/datasets" : c.data_dir;
  throw Error("no dataset for " + c.env_name + "; looked for:" + searched + "\nmake it with: edac collect dataset " +
              n.env + " " + n.kind + " --out " + out_dir + "/" + n.env + "-" + n.kind + ".hdf5" +
              (n.kind == "medium-replay" || n.kind == "full-replay"
                   ? "  (replay kinds need the training run: see edac collect dataset --help)"
                   : ""));
}

std::string newest_checkpoint(const std::string& run_dir) {
  const auto all = step_checkpoints(run_dir);
  return all.empty() ? std::string() : all.back().second;
}

TrainResult train(const TrainConfig& config, bool overwrite, const TrainHooks& hooks) {
  TrainConfig c = config;
  validate(c);
  resolve_defaults(c);
  // Everything that can fail on the input fails here, before the run directory is touched.
  check_memory(c, env::env_spec(c.env_name));
  PreparedData data = prepare_data(c, env::env_spec(c.env_name));
  if (c.run_dir.empty()) c.run_dir = default_run_dir(c);
  const std::string run_dir = c.run_dir;
  std::error_code ec;
  const bool existed = fs::exists(run_dir, ec);
  if (existed) {
    if (!overwrite)
      throw Error("run directory '" + run_dir + "' already exists; use --resume " + run_dir +
                  " to continue it, --overwrite to replace it, or --run_dir to choose another");
    if (!fs::is_directory(run_dir, ec)) throw Error("'" + run_dir + "' exists and is not a directory");
  }
  fs::create_directories(run_dir, ec);
  if (ec) throw Error("cannot create run directory '" + run_dir + "': " + ec.message());
  const io::RunDirectoryLock lock(run_dir);  // before --overwrite removes anything a running run writes
  if (existed) {
    // Only what a run writes is removed: anything else in the folder stays.
    for (const char* name : {"config.yaml", "metrics.jsonl", "metrics.csv", "timing.jsonl", kEventsFile, "summary.json"})
      fs::remove(fs::path(run_dir) / name, ec);
    fs::remove_all(fs::path(run_dir) / "checkpoints", ec);
  }
  io::write_file_atomically((fs::path(run_dir) / "config.yaml").string(), to_yaml(c));
  return run_loop(c, std::move(data), run_dir, false, false, hooks);
}

TrainResult resume(const std::string& run_dir, const std::vector<std::pair<std::string, std::string>>& overrides,
                   const TrainHooks& hooks) {
  const std::string config_path = (fs::path(run_dir) / "config.yaml").string();
  std::error_code ec;
  if (!fs::exists(config_path, ec)) throw Error(run_dir + ": not a run directory (no config.yaml)");
  const io::RunDirectoryLock lock(run_dir);
  TrainConfig c;
  std::vector<std::string> notes;
  ConfigOrigins origins;
  apply_yaml_file(c, config_path, notes, &origins);
  const std::string fingerprint = config_fingerprint(c);
  bool config_changed = false;
  for (const auto& [key, value] : overrides) {
    std::string k = key;
    std::replace(k.begin(), k.end(), '-', '_');
    if (k != "threads" && k != "eval_envs" && k != "progress" && k != "num_epochs" && k != "keep_checkpoints")
      throw Error("--" + key + ": cannot be changed on --resume (only threads, eval_envs, progress, keep_checkpoints "
                  "and num_epochs can); start a new run for other settings");
    apply_override(c, k, value, notes, &origins);
    config_changed = true;
  }
  validate(c, origins);
  if (config_fingerprint(c) != fingerprint) throw Error("internal: resume overrides changed the fingerprint");
  c.run_dir = run_dir;
  check_memory(c, env::env_spec(c.env_name));
  return run_loop(c, prepare_data(c, env::env_spec(c.env_name)), run_dir, true, config_changed, hooks);
}

}  // namespace edac::train
