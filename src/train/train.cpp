#include "train/train.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "algo/registry.h"
#include "core/error.h"
#include "core/memory_limit.h"
#include "core/text.h"
#include "core/thread_pool.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "env/environment.h"
#include "nn/gemm.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "io/run_lock.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "io/append_file.h"
#include "io/tensorboard.h"
#include "io/json_number.h"
#include "train/checkpoint.h"
#include "train/dataset.h"
#include "core/number_text.h"
#include "train/progress.h"
#include "train/resolve.h"

namespace edac::train {
namespace fs = std::filesystem;

namespace {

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
  const double available = usable_memory_bytes();
  if (needed > available)
    throw Error("config: " + c.algorithm + " with num_critics " + std::to_string(c.num_critics) + ", hidden_dim " +
                std::to_string(c.hidden_dim) + " and batch_size " + std::to_string(c.batch_size) + " needs about " +
                format_gib(needed) + " of memory; this machine has " + format_gib(available) +
                " (lower num_critics, hidden_dim or batch_size)");
}

void write_summary(const std::string& run_dir, const TrainConfig& c, const RunProgress& s, long long updates,
                   RunState status, const std::string& dataset) {
  nlohmann::json j{{"status", run_state_name(status)},
                   {"algorithm", c.algorithm},
                   {"env_name", c.env_name},
                   {"dataset", dataset},
                   {"train_seed", c.train_seed},
                   {"epochs", s.epoch},
                   {"num_epochs", c.num_epochs},
                   {"updates", updates},
                   {"last", {{"normalized_score", io::json_number(s.last_score)}, {"return", io::json_number(s.last_return)}}},
                   {"best",
                    {{"normalized_score", io::json_number(s.best_score)},
                     {"return", io::json_number(s.best_return)},
                     {"epoch", s.best_epoch}}},
                   {"wall_s", s.wall_s}};
  io::write_file_atomically((fs::path(run_dir) / kSummaryFile).string(), j.dump(2) + "\n");
}

std::string default_run_dir(const TrainConfig& c) {
  const data::DatasetName n = data::parse_dataset_name(c.env_name);
  const std::string task = n.env.empty() ? c.env_name : n.env + (n.kind.empty() ? "" : "-" + n.kind);
  return "runs/" + c.algorithm + "-" + task + "-seed" + std::to_string(c.train_seed);
}

// "1 epoch", "3 epochs".
std::string counted(long long n, const std::string& noun) {
  std::string out = std::to_string(n) + " " + noun;
  if (n != 1) out += 's';
  return out;
}

// The files a run appends to, each cut back to the checkpoint's length when resuming.
struct RunFiles {
  RunFiles(const fs::path& dir, bool resuming, const RunProgress& s)
      : metrics_jsonl((dir / kMetricsJsonlFile).string(), resuming ? s.metrics_jsonl_bytes : 0),
        metrics_csv((dir / kMetricsCsvFile).string(), resuming ? s.metrics_csv_bytes : 0),
        timing((dir / kTimingFile).string(), resuming ? s.timing_bytes : 0),
        events((dir / kEventsFile).string(), resuming ? s.events_bytes : 0) {}
  io::AppendFile metrics_jsonl, metrics_csv, timing;
  io::EventWriter events;
};

// The loop shared by new and resumed runs.
// `replace_old_run` (a new run with --overwrite) removes the old run's results: called only when
// the new run first writes its files (its first epoch's end, or a stop), so that a learner that
// cannot be built (bf16 on a CPU without it) or fails before then leaves the old results as
// they were.
TrainResult run_loop(const TrainConfig& c, PreparedData data, const std::string& run_dir,
                     const io::RunDirectoryLock& lock, bool resuming, bool rewrite_config, const TrainHooks& hooks,
                     const std::function<void()>& replace_old_run = {}) {
  const env::EnvSpec spec = env::env_spec(c.env_name);
  const int threads = c.threads > 0 ? c.threads : available_cores();
  const int eval_envs = c.eval_envs > 0 ? c.eval_envs : threads;
  ThreadPool pool(threads, nn::init_kernel_thread);
  std::unique_ptr<algo::Learner> learner = algo::find_learner(c.algorithm).make(c, learner_context(c, spec), pool);
  const std::int64_t transitions = data.transitions.size;
  data::ReplayBuffer buffer(std::move(data.transitions));  // the only copy from here on

  RunProgress s;
  s.sampling_rng = Rng(static_cast<std::uint64_t>(c.train_seed), "sampling");
  const fs::path dir(run_dir);
  fs::create_directories(dir / "checkpoints");
  std::string resume_note;
  if (resuming) {
    io::remove_temporary_files((dir / "checkpoints").string());
    const auto checkpoints = step_checkpoints(run_dir);
    if (checkpoints.empty()) {
      std::error_code ec;
      if (fs::exists(dir / "checkpoints" / "best.safetensors", ec))
        throw Error(run_dir + ": no step checkpoint to resume from; its checkpoints/best.safetensors is still a policy "
                              "(edac eval, export and render read it): a new run with --run_dir elsewhere keeps it, "
                              "where --overwrite would remove it");
      throw Error(run_dir + ": no checkpoint to resume from (start a new run with --overwrite)");
    }
    try {
      resume_note = load_checkpoint(checkpoints.back().second, *learner, s, c, data);
    } catch (const FewerEpochsThanDone&) {
      throw;
    } catch (const Error& e) {
      if (checkpoints.size() < 2) throw;
      // The newest may be damaged (a disk error, a copy cut short): say how to go on from the one before.
      throw Error(std::string(e.what()) + "\nif that file is damaged, an older checkpoint is there: move " +
                  checkpoints.back().second + " aside to resume from " + checkpoints[checkpoints.size() - 2].second);
    }
  }
  const long long total_updates = static_cast<long long>(c.num_epochs) * c.num_updates_on_epoch;
  if (resuming && learner->step() > total_updates)
    throw Error(run_dir + ": the checkpoint is at update " + std::to_string(learner->step()) +
                ", beyond num_epochs × num_updates_on_epoch = " + std::to_string(total_updates));

  // The run's files are opened (and, resuming, cut back to the checkpoint) only once the first
  // update has shown the checkpoint fits the learner, so a refused resume changes nothing.
  std::optional<RunFiles> files;
  auto open_files = [&]() -> RunFiles& {
    // Called before each epoch's rows and checkpoints, and before the checkpoint of a stop: no
    // epoch's files go to a directory that is no longer the one locked, where they would mix
    // with another run's.
    lock.require_guards_its_path();
    if (!files) {
      if (!resuming) {
        io::write_file_atomically((dir / "config.yaml").string(), to_yaml(c));
        if (replace_old_run) replace_old_run();
      }
      if (resuming && rewrite_config) io::write_file_atomically((dir / "config.yaml").string(), to_yaml(c));
      files.emplace(dir, resuming, s);
    }
    return *files;
  };

  Progress progress(c.progress, hooks);
  progress.line("edac train: " + c.algorithm + " on " + c.env_name + " (" + std::to_string(transitions) +
                " transitions from " + data.path + "), " + counted(c.num_epochs, "epoch") + " × " +
                counted(c.num_updates_on_epoch, "update") + " = " + counted(total_updates, "update") + ", " +
                counted(threads, "thread") + "; run " + run_dir);
  if (resuming && learner->step() == total_updates && hooks.message) {
    std::string finished = "this run has done all its " + counted(total_updates, "update") + " (" +
                           counted(c.num_epochs, "epoch") + "); nothing to train. To train it further: edac train --resume ";
    finished += run_dir;
    finished += " --num_epochs " + std::to_string(c.num_epochs * 2);
    hooks.message(finished);
  }
  if (resuming)
    progress.line("resumed at update " + std::to_string(learner->step()) + " (epoch " + std::to_string(s.epoch) + ")");
  if (!resume_note.empty() && hooks.message) hooks.message(resume_note);  // shown even with progress none

  data::SampledBatch batch;
  const auto run_start = std::chrono::steady_clock::now();
  const double wall_before = s.wall_s;
  auto elapsed = [&] { return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count(); };
  const long long updates_at_start = learner->step();
  RunState status = RunState::finished;
  auto epoch_start = std::chrono::steady_clock::now();
  long long epoch_start_updates = learner->step();
  bool metrics_checked = false;

  // Flushes every appended file (their lengths go into the checkpoint), then writes it.
  auto write_checkpoint = [&](const std::string& file_name) {
    auto& [metrics_jsonl, metrics_csv, timing, events] = open_files();
    s.metrics_jsonl_bytes = metrics_jsonl.sync();
    s.metrics_csv_bytes = metrics_csv.sync();
    s.timing_bytes = timing.sync();
    s.events_bytes = events.sync();
    s.wall_s = elapsed();
    save_checkpoint((dir / "checkpoints" / file_name).string(), *learner, s, c, data);
  };
  // A step checkpoint, keeping only the newest keep_checkpoints.
  auto checkpoint = [&] {
    write_checkpoint(io::step_file_name(learner->step()));
    auto all = step_checkpoints(run_dir);
    for (std::size_t i = 0; i + c.keep_checkpoints < all.size(); ++i) fs::remove(all[i].second);
  };

  while (s.epoch < c.num_epochs) {
    for (; s.update_in_epoch < c.num_updates_on_epoch; ++s.update_in_epoch) {
      if (hooks.stop_requested && hooks.stop_requested()) {
        status = RunState::interrupted;
        break;
      }
      buffer.sample(s.sampling_rng, c.batch_size, batch);
      const algo::Batch<float> b{batch.observations, batch.actions, batch.rewards, batch.next_observations,
                                 batch.terminals};
      algo::UpdateMetrics m;
      try {
        m = learner->update(b);
      } catch (const NonFiniteError& e) {
        // The parameters are as before this update; the run directory says what happened (its
        // files, a new run's config included, as of the newest checkpoint) — unless this new run
        // was to replace one and has written nothing yet: that one is left as it was.
        if (!resuming && replace_old_run && !files)
          throw Error(std::string(e.what()) + "; the run stopped before its first epoch ended, and " + run_dir +
                      " is left as it was");
        open_files();
        write_summary(run_dir, c, s, learner->step(), RunState::failed, data.path);
        const std::string newest = newest_checkpoint(run_dir);
        throw Error(std::string(e.what()) + "; the run stopped (summary.json: failed)" +
                    (newest.empty() ? "" : "; its newest checkpoint is " + newest));
      }
      if (s.metric_names.empty()) {
        for (const auto& [name, v] : m) s.metric_names.push_back(name);
        s.metric_sums.assign(m.size(), 0.0);
      } else if (!metrics_checked) {
        // A resumed run's sums come from its checkpoint: they must be this learner's metrics.
        std::vector<std::string> names;
        for (const auto& [name, v] : m) names.push_back(name);
        if (names != s.metric_names)
          throw Error(newest_checkpoint(run_dir) + ": run.metric_sums holds " + join(s.metric_names) + "; " +
                      c.algorithm + " reports " + join(names) + " (the checkpoint was altered?)");
      }
      metrics_checked = true;
      for (std::size_t i = 0; i < m.size(); ++i) s.metric_sums[i] += m[i].second;
      const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
      progress.update(learner->step(), total_updates, (learner->step() - updates_at_start) / std::max(run_s, 1e-9),
                      s.last_score);
    }
    if (status == RunState::interrupted) break;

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
    auto& [metrics_jsonl, metrics_csv, timing, events] = open_files();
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
    // Every epoch's rows are visible at once (status, dashboard, TensorBoard); the checkpoint
    // records how far they are durable, and a resume cuts them back to that.
    metrics_jsonl.flush();
    metrics_csv.flush();
    timing.flush();
    events.flush();

    std::string text = "epoch " + std::to_string(s.epoch) + "/" + std::to_string(c.num_epochs) + "  " +
                       std::to_string(updates) + " updates  " + format_number(std::round(rate * 10) / 10) + " upd/s";
    if (evaluate) {
      char b[96];
      std::snprintf(b, sizeof b, "  return %.1f  normalized %.1f (best %.1f)", s.last_return, s.last_score, s.best_score);
      text += b;
    }
    const double eta_s = (total_updates - updates) / std::max(rate, 1e-9);
    if (evaluate || !progress.bar()) progress.line(text + "  ETA " + format_duration(eta_s));
    if (updates - updates_at_start == c.num_updates_on_epoch && updates < total_updates && hooks.message) {
      // The first epoch of this process measured the rate: what the whole run will take.
      std::string plan = "measured " + format_number(std::round(rate * 10) / 10) + " updates/s: the remaining " +
                         counted(total_updates - updates, "update") + " take about " + format_duration(eta_s);
      if (eta_s > 86400)
        plan += "\nwarning: that is more than a day on this machine; fewer epochs (--num_epochs), a smaller ensemble "
                "(--num_critics) or more cores shorten it (docs/performance.md)";
      hooks.message(plan);
    }

    s.update_in_epoch = 0;
    s.metric_sums.assign(s.metric_sums.size(), 0.0);
    if (new_best) write_checkpoint("best.safetensors");
    if (s.epoch % c.checkpoint_every == 0 || s.epoch == c.num_epochs) checkpoint();
    if (evaluate || s.epoch == c.num_epochs) write_summary(run_dir, c, s, updates, s.epoch == c.num_epochs ? RunState::finished : RunState::running, data.path);
    if (hooks.epoch_done) hooks.epoch_done(row.dump());
    epoch_start = std::chrono::steady_clock::now();
    epoch_start_updates = updates;
  }
  progress.finish();
  if (status == RunState::interrupted) {
    checkpoint();
    write_summary(run_dir, c, s, learner->step(), RunState::interrupted, data.path);
    progress.line("interrupted at update " + std::to_string(learner->step()) + "; checkpoint written. Continue with: edac train --resume " + run_dir);
  } else {
    write_summary(run_dir, c, s, learner->step(), RunState::finished, data.path);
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

double estimated_memory_bytes(const TrainConfig& config) {
  TrainConfig c = config;
  resolve_defaults(c);
  return algo::find_learner(c.algorithm).estimated_bytes(c, learner_context(c, env::env_spec(c.env_name)));
}

TrainResult train(const TrainConfig& config, bool overwrite, const TrainHooks& hooks) {
  TrainConfig c = config;
  validate(c);
  resolve_defaults(c);
  // Stored absolute in config.yaml, so that a resume from another working directory (a Slurm
  // requeue, a later session) finds the same file.
  for (std::string* path : {&c.dataset, &c.data_dir})
    if (!path->empty() && fs::path(*path).is_relative()) *path = fs::absolute(*path).lexically_normal().string();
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
  // Only what a run writes is removed (config.yaml is replaced just before): anything else in
  // the folder stays.
  const auto replace_old_run = [run_dir] {
    std::error_code ignored;
    for (const char* name : kRunOutputFiles)
      fs::remove(fs::path(run_dir) / name, ignored);
    for (const auto& [step, file] : step_checkpoints(run_dir)) fs::remove(file, ignored);
    fs::remove(fs::path(run_dir) / "checkpoints" / "best.safetensors", ignored);
    io::remove_temporary_files((fs::path(run_dir) / "checkpoints").string());
  };
  return run_loop(c, std::move(data), run_dir, lock, false, false, hooks, existed ? std::function<void()>(replace_old_run) : nullptr);
}

TrainResult resume(const std::string& run_dir, const std::vector<std::pair<std::string, std::string>>& overrides,
                   const TrainHooks& hooks) {
  if (!fs::exists(fs::path(run_dir) / "config.yaml")) throw Error(run_dir + ": not a run directory (no config.yaml)");
  const io::RunDirectoryLock lock(run_dir);  // before config.yaml is read: a running run may still rewrite it
  const ResumedConfig r = resolve_resume(run_dir, overrides);
  check_memory(r.config, env::env_spec(r.config.env_name));
  return run_loop(r.config, prepare_data(r.config, env::env_spec(r.config.env_name)), run_dir, lock, true,
                  r.changed_by_overrides, hooks);
}

}  // namespace edac::train
