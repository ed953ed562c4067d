#include "collect/collect.h"
#include "collect/rows.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "algo/sac_n.h"
#include "core/error.h"
#include "core/text.h"
#include "core/thread_pool.h"
#include "data/d4rl.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "env/rollout.h"
#include "nn/gemm.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "io/append_file.h"
#include "io/run_lock.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "core/state_visitor.h"

namespace edac::collect {
namespace fs = std::filesystem;

namespace {

// v3: the checksum covers the metadata too (io::state_checksum); v2 states (tensor data
// checksummed only) still resume, their fields checked one by one. v1 states, keyed by hand,
// are refused with the format named.
const io::StateFormat kCollectStateFormat{"edac-collect-state-v3", "edac-collect-state-v2"};
constexpr const char* kStateFile = "state.safetensors";

// Everything a resumed collect_train needs beyond the learner and the buffer. Saved only at
// episode boundaries, where the next observation is the reset of episode `episode`, so no
// simulator state has to be carried over.
struct CollectState {
  std::int64_t step = 0;  // env steps done
  int episode = 0;        // the episode the next step belongs to
  Rng sampler, random, noise;
  CollectTrainResult result;
  double seconds = 0;         // training time before this process
  std::int64_t log_bytes = 0;  // training_log.jsonl up to this state

  // Every field by name, stored as "run.<name>". The checkpoint records keep step and
  // evaluation; their files are where io::step_file_name puts them.
  void visit(StateVisitor& v) {
    visit_integer(v, "step", step);
    visit_integer(v, "episode", episode);
    v.rng("rng.sampling", sampler);
    v.rng("rng.random_actions", random);
    v.rng("rng.behaviour_noise", noise);
    nlohmann::json records = nlohmann::json::array();
    for (const auto& c : result.checkpoints)
      records.push_back({c.step, io::double_bits(c.eval_return), io::double_bits(c.normalized_score)});
    std::string records_text = records.dump();
    v.text("checkpoints", records_text);
    result.checkpoints.clear();
    try {
      for (const auto& item : nlohmann::json::parse(records_text)) {
        CheckpointRecord rec;
        rec.step = item.at(0).get<std::int64_t>();
        rec.eval_return = io::bits_double(item.at(1).get<std::string>(), "run.checkpoints");
        rec.normalized_score = io::bits_double(item.at(2).get<std::string>(), "run.checkpoints");
        result.checkpoints.push_back(rec);
      }
    } catch (const nlohmann::json::exception&) {
      throw Error("metadata 'run.checkpoints' is malformed");
    }
    v.real("seconds", seconds);
    visit_integer(v, "log_bytes", log_bytes);
  }
};

nlohmann::json options_json(const CollectTrainOptions& o) {
  return {{"env", o.env},
          {"steps", o.steps},
          {"seed", o.seed},
          {"start_steps", o.start_steps},
          {"batch_size", o.batch_size},
          {"buffer_size", o.buffer_size},
          {"checkpoint_every", o.checkpoint_every},
          {"state_every", o.state_every},
          {"eval_episodes", o.eval_episodes},
          {"select_dataset_rows", o.select_dataset_rows},
          {"hidden", o.hidden},
          {"precision", nn::to_string(o.precision)}};
}

algo::SacNConfig learner_config(const CollectTrainOptions& o, const env::EnvSpec& spec) {
  algo::SacNConfig config;
  config.obs_dim = spec.obs_dim;
  config.act_dim = spec.act_dim;
  config.num_critics = 2;
  config.eta = 0;
  config.critic_hidden = config.actor_hidden = o.hidden;
  config.batch_size = o.batch_size;
  config.seed = o.seed;
  config.precision = o.precision;
  return config;
}

// The replay buffer's arrays as the state file stores them (`buffer.<name>`): float values or
// 0/1 flags, `width` per row (a dimension of the dataset, or 1).
struct BufferArray {
  const char* name;
  std::vector<float> data::D4rlDataset::*values;
  std::vector<std::uint8_t> data::D4rlDataset::*flags;
  int data::D4rlDataset::*width;
  std::int64_t row_width(const data::D4rlDataset& d) const { return width ? d.*width : 1; }
};

using D = data::D4rlDataset;
const BufferArray kBufferArrays[] = {
    {"observations", &D::observations, nullptr, &D::obs_dim},
    {"next_observations", &D::next_observations, nullptr, &D::obs_dim},
    {"actions", &D::actions, nullptr, &D::act_dim},
    {"rewards", &D::rewards, nullptr, nullptr},
    {"qpos", &D::qpos, nullptr, &D::nq},
    {"qvel", &D::qvel, nullptr, &D::nv},
    {"action_log_probs", &D::action_log_probs, nullptr, nullptr},
    {"terminals", nullptr, &D::terminals, nullptr},
    {"timeouts", nullptr, &D::timeouts, nullptr},
};

void save_state(const fs::path& dir, const CollectTrainOptions& o, algo::SacNLearner& learner,
                const data::DatasetBuilder& buffer, const CollectState& s, double seconds) {
  io::TensorFile f;
  io::save_fields(f, "learner", [&](StateVisitor& v) { learner.visit_state(v); });
  const data::D4rlDataset& d = buffer.dataset();
  for (const BufferArray& a : kBufferArrays) {
    const std::int64_t width = a.row_width(d);
    const auto n = static_cast<std::ptrdiff_t>(d.rows * width);
    io::Tensor t;
    t.shape = {d.rows, width};
    if (a.values) t.values.assign((d.*a.values).begin(), (d.*a.values).begin() + n);
    else t.values.assign((d.*a.flags).begin(), (d.*a.flags).begin() + n);
    f.tensors[std::string("buffer.") + a.name] = std::move(t);
  }
  CollectState copy = s;
  copy.seconds = seconds;
  std::string options = options_json(o).dump();
  io::save_fields(f, "run", [&](StateVisitor& v) {
    v.text("options", options);
    copy.visit(v);
  });
  io::write_state_file((dir / kStateFile).string(), f, kCollectStateFormat.current);
}

// Online SAC's behaviour: uniform actions from the run's random_actions stream for the first
// start_steps steps, then actions sampled from the learner's current actor with the run's
// behaviour_noise stream. Both streams run across episodes (they are saved in the state file),
// so reset() does not reseed them.
class OnlineBehaviour final : public env::Policy {
 public:
  OnlineBehaviour(const nn::TanhGaussianActor<float>& actor, const env::EnvSpec& spec, int start_steps, Rng& random,
                  Rng& noise)
      : actor_(actor), spec_(spec), start_steps_(start_steps), random_(random), noise_(noise), ws_(actor, 1),
        obs_(spec.obs_dim), act_(spec.act_dim), eps_(spec.act_dim) {}
  // Steps done before the next episode starts.
  void set_step(std::int64_t step) { step_ = step; }
  void act(std::span<const double> observation, std::span<double> action) override {
    if (++step_ <= start_steps_) {
      for (auto& a : action) a = random_.uniform(spec_.action_low, spec_.action_high);
      log_prob_ = env::UniformPolicy::box_log_prob(spec_);
      return;
    }
    for (int i = 0; i < spec_.obs_dim; ++i) obs_[i] = static_cast<float>(observation[i]);
    for (auto& x : eps_) x = static_cast<float>(noise_.normal());
    float lp = 0;
    nn::actor_sample(actor_, 1, obs_.data(), eps_.data(), ws_, act_.data(), spec_.act_dim, &lp);
    for (int k = 0; k < spec_.act_dim; ++k) action[k] = act_[k];
    log_prob_ = lp;
  }
  double log_prob() const override { return log_prob_; }

 private:
  const nn::TanhGaussianActor<float>& actor_;
  const env::EnvSpec& spec_;
  std::int64_t start_steps_, step_ = 0;
  Rng &random_, &noise_;
  nn::ActorWorkspace<float> ws_;
  std::vector<float> obs_, act_, eps_;
  double log_prob_ = 0;
};

// The training loop from state `s` (a fresh one: step 0) to options.steps, or to the first
// episode end after `stop_requested` says so.
CollectTrainResult run_collect(const CollectTrainOptions& o, const SelectTargets& targets, const fs::path& dir,
                               const io::RunDirectoryLock& lock, algo::SacNLearner& learner,
                               data::DatasetBuilder& buffer, CollectState& s, int threads,
                               const std::function<void(const CheckpointRecord&)>& progress,
                               const std::function<bool()>& stop_requested) {
  auto e = env::make_env(o.env);
  const env::EnvSpec spec = e->spec();
  data::SampledBatch batch;
  CollectTrainResult& result = s.result;
  std::ofstream log(dir / "training_log.jsonl", s.step == 0 ? std::ios::trunc : std::ios::app);
  if (!log) throw Error((dir / "training_log.jsonl").string() + ": cannot open for writing");
  const auto start = std::chrono::steady_clock::now();
  auto seconds_so_far = [&] {
    return s.seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  OnlineBehaviour behaviour(learner.actor(), spec, o.start_steps, s.random, s.noise);
  std::int64_t step = s.step;
  std::int64_t next_state_step = (s.step / o.state_every + 1) * o.state_every;
  bool stop = false, stop_asked = false;
  // One env step: into the buffer, one update, and at the episode's end the state file.
  const env::StepHook record = record_rows(buffer, spec.max_episode_steps);
  const env::StepHook on_step = [&](const env::StepRecord& r) {
    ++step;
    record(r);
    const bool episode_ended = r.result->done();
    if (episode_ended) ++s.episode;

    if (step >= o.start_steps && buffer.rows() >= 1) {
      buffer.sample(s.sampler, o.batch_size, batch, o.buffer_size);
      learner.update({batch.observations, batch.actions, batch.rewards, batch.next_observations, batch.terminals});
    }

    if (step % o.checkpoint_every == 0 || step == o.steps) {
      const auto snapshot = learner.actor();
      const auto eval = eval::evaluate_actor(snapshot, o.env, o.eval_episodes, o.seed + 7777, std::min(threads, o.eval_episodes));
      CheckpointRecord rec;
      rec.step = step;
      rec.eval_return = eval.mean_return;
      rec.normalized_score = eval.mean_normalized_score;
      rec.file = (dir / "policies" / io::step_file_name(step)).string();
      std::map<std::string, std::string> meta = base_metadata(spec.name, "checkpoint", o.seed);
      meta["steps"] = std::to_string(step);
      meta["eval_return"] = std::to_string(eval.mean_return);
      meta["eval_normalized_score"] = std::to_string(eval.mean_normalized_score);
      meta["eval_episodes"] = std::to_string(o.eval_episodes);
      lock.require_guards_its_path();
      policy::save_actor(rec.file, snapshot, meta);
      result.checkpoints.push_back(rec);
      log << nlohmann::json{{"step", step}, {"eval_return", eval.mean_return},
                            {"normalized_score", eval.mean_normalized_score}, {"alpha", learner.sac().alpha()},
                            {"seconds", seconds_so_far()}}.dump()
          << "\n";
      log.flush();
      s.log_bytes = static_cast<std::int64_t>(log.tellp());
      if (progress) progress(rec);
    }

    // Polled every step (a signal must never wait for a long first episode), acted on at the
    // episode's end, where the state can be saved.
    stop_asked = stop_asked || (stop_requested && stop_requested());
    if (episode_ended) {
      stop = stop_asked;
      if (step >= next_state_step || stop) {
        lock.require_guards_its_path();
        s.step = step;
        save_state(dir, o, learner, buffer, s, seconds_so_far());
        next_state_step = (step / o.state_every + 1) * o.state_every;
      }
    }
    return step < o.steps && !stop;
  };
  while (step < o.steps && !stop) {
    behaviour.set_step(step);
    env::rollout(*e, behaviour, env::episode_seed(o.seed, s.episode), on_step);
  }
  if (stop && step < o.steps) {
    result.interrupted = true;
    result.steps_done = step;
    result.seconds = seconds_so_far();
    return result;
  }
  result.steps_done = o.steps;
  result.seconds = seconds_so_far();

  lock.require_guards_its_path();
  data::D4rlDataset full = buffer.dataset();
  full.metadata = base_metadata(spec.name, "full-replay", o.seed);
  full.metadata["algorithm"] = "SAC";
  data::write_d4rl((dir / "buffer.hdf5").string(), full);
  nlohmann::json summary{{"env", spec.name},
                         {"steps", o.steps},
                         {"seed", o.seed},
                         {"hidden", o.hidden},
                         {"precision", nn::to_string(o.precision)},
                         {"buffer_size", o.buffer_size},
                         {"seconds", result.seconds}};
  SelectOptions select;
  select.run_dir = dir.string();
  select.targets = targets;
  select.threads = threads;
  select.dataset_rows = o.select_dataset_rows;
  result.selection = select_and_summarize(select, summary, lock);
  return result;
}

// A state's fields must agree with each other and with its options before anything is resumed.
void check_state(const std::string& path, const CollectState& s, const CollectTrainOptions& o) {
  auto fail = [&](const std::string& what) { throw Error(path + ": " + what + " (the state file was altered?)"); };
  if (s.step < 0 || s.step > o.steps)
    fail("run.step = " + std::to_string(s.step) + " is outside 0.." + std::to_string(o.steps) + " (the run's steps)");
  if (s.episode < 0 || s.episode > s.step) fail("run.episode = " + std::to_string(s.episode) + " does not fit run.step");
  if (!std::isfinite(s.seconds) || s.seconds < 0) fail("run.seconds is not a time");
  if (s.log_bytes < 0) fail("run.log_bytes is negative");
  std::int64_t previous = 0;
  for (const CheckpointRecord& rec : s.result.checkpoints) {
    if (rec.step <= previous || rec.step > s.step)
      fail("run.checkpoints: step " + std::to_string(rec.step) + " is out of order or beyond run.step");
    if (!std::isfinite(rec.eval_return) || !std::isfinite(rec.normalized_score))
      fail("run.checkpoints: step " + std::to_string(rec.step) + " has a non-finite return");
    previous = rec.step;
  }
}

// A state is saved at an episode end: its buffer holds exactly `episodes` ended episodes.
void check_episode_ends(const std::string& path, const data::D4rlDataset& rows, int episodes) {
  std::int64_t ends = 0;
  for (std::int64_t i = 0; i < rows.rows; ++i) ends += rows.terminals[i] || rows.timeouts[i];
  const bool last_row_ends = rows.rows == 0 || rows.terminals[rows.rows - 1] || rows.timeouts[rows.rows - 1];
  if (ends != episodes || !last_row_ends)
    throw Error(path + ": its buffer holds " + std::to_string(ends) + " ended episodes" +
                (last_row_ends ? std::string() : std::string(" and a partial one")) + ", run.episode says " +
                std::to_string(episodes) + " (the state file was altered?)");
}

void check_train_options(const CollectTrainOptions& o) {
  require(o.steps >= 1, "--steps must be at least 1");
  require(o.checkpoint_every >= 1, "--checkpoint-every must be at least 1");
  require(o.state_every >= 1, "--state-every must be at least 1");
  require(o.batch_size >= 1, "the batch size must be at least 1");
  require(o.buffer_size >= 1, "--buffer-size must be at least 1");
  require(o.eval_episodes >= 1, "--eval-episodes must be at least 1");
  require(o.select_dataset_rows >= 2, "--dataset-rows must be at least 2");
  require(!o.hidden.empty() && std::all_of(o.hidden.begin(), o.hidden.end(), [](int h) { return h >= 1; }),
          "--hidden must be positive layer sizes");
  const std::string bad_path = unrepresentable_text(o.out_dir);
  require(bad_path.empty(), "--out '" + printable(o.out_dir) + "' has " + bad_path +
                                ", which the run's files cannot record; choose another directory name");
}

// --overwrite: everything a collect run writes, and only that, so that nothing of the old run
// (its checkpoints, buffer or selection) is taken for the new one's.
void remove_run_files(const fs::path& dir) {
  for (const char* name : {kStateFile, "training_log.jsonl", "buffer.hdf5", "collect.json", "selection.json",
                           "medium.safetensors", "expert.safetensors"})
    fs::remove(dir / name);
  io::remove_temporary_files(dir.string());
  std::error_code ec;
  if (fs::is_directory(dir / "policies", ec)) {
    io::remove_temporary_files((dir / "policies").string());
    for (const auto& entry : fs::directory_iterator(dir / "policies")) {
      long long step = 0;
      if (std::sscanf(entry.path().filename().c_str(), "step_%lld.safetensors", &step) == 1) fs::remove(entry.path());
    }
  }
}

}  // namespace

CollectTrainResult collect_train(const CollectTrainOptions& o, const SelectTargets& targets,
                                 const std::function<void(const CheckpointRecord&)>& progress,
                                 const std::function<bool()>& stop_requested) {
  check_train_options(o);
  require(!o.out_dir.empty(), "--out is required");
  nn::require_precision_supported(o.precision);
  const env::EnvSpec spec = env::env_spec(o.env);
  const fs::path dir(o.out_dir);
  prepare_output(dir, true, o.overwrite);
  const io::RunDirectoryLock lock(dir.string());
  if (o.overwrite) remove_run_files(dir);
  fs::create_directories(dir / "policies");

  const int threads = o.threads > 0 ? o.threads : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  algo::SacNLearner learner(learner_config(o, spec), pool);
  data::DatasetBuilder buffer(spec.obs_dim, spec.act_dim, spec.nq, spec.nv, o.steps);
  CollectState s;
  s.sampler = Rng(o.seed, "sampling");
  s.random = Rng(o.seed, "random_actions");
  s.noise = Rng(o.seed, "behaviour_noise");
  return run_collect(o, targets, dir, lock, learner, buffer, s, threads, progress, stop_requested);
}

CollectTrainResult resume_collect_train(const std::string& run_dir, std::int64_t steps, int threads_option,
                                        const SelectTargets& targets,
                                        const std::function<void(const CheckpointRecord&)>& progress,
                                        const std::function<bool()>& stop_requested) {
  const fs::path dir(run_dir);
  const std::string path = (dir / kStateFile).string();
  if (!fs::exists(path))
    throw Error(run_dir + ": no " + kStateFile +
                " to resume from (not an edac collect train directory, or stopped before its first state was saved)");
  const io::RunDirectoryLock lock(run_dir);
  io::CheckedStateFile f(path, kCollectStateFormat, "collect state");

  CollectState s;
  std::string options;
  io::load_fields(f.file(), path, "run", [&](StateVisitor& v) {
    v.text("options", options);
    s.visit(v);
  });
  CollectTrainOptions o;
  try {
    const auto j = nlohmann::json::parse(options);
    o.env = j.at("env").get<std::string>();
    o.steps = j.at("steps").get<std::int64_t>();
    o.seed = j.at("seed").get<std::uint64_t>();
    o.start_steps = j.at("start_steps").get<int>();
    o.batch_size = j.at("batch_size").get<int>();
    o.buffer_size = j.value("buffer_size", std::int64_t{1000000});  // states written before it was an option
    o.checkpoint_every = j.at("checkpoint_every").get<int>();
    o.state_every = j.at("state_every").get<int>();
    o.eval_episodes = j.at("eval_episodes").get<int>();
    o.select_dataset_rows = j.value("select_dataset_rows", std::int64_t{1000000});  // states from before the option
    o.hidden = j.at("hidden").get<std::vector<int>>();
    o.precision = nn::parse_precision(j.value("precision", std::string("fp32")));  // states from before the option
    // ("medium_return" in states before select_policies was a threshold of training; unused.)
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": metadata 'run.options' is malformed");
  } catch (const Error& e) {
    throw Error(path + ": metadata 'run.options': " + e.what());
  }
  nn::require_precision_supported(o.precision);
  o.out_dir = run_dir;
  if (fs::exists(dir / "collect.json")) {
    // Extending re-runs from the last state (an episode end), so a smaller --steps would overwrite the
    // finished run's later policies and buffer with a shorter run. The finished count is
    // collect.json's: an extension can finish without saving a newer state.
    std::int64_t finished = 0;
    try {
      finished = read_summary(dir).at("steps").get<std::int64_t>();
    } catch (const nlohmann::json::exception&) {
      throw Error((dir / "collect.json").string() + ": no integer 'steps'");
    }
    if (steps <= 0)
      throw Error(run_dir + ": this run finished its " + std::to_string(finished) +
                  " steps; pass --steps with a larger number to extend it");
    if (steps <= finished)
      throw Error("--steps " + std::to_string(steps) + " would not extend this run, which finished its " +
                  std::to_string(finished) + " steps");
  }
  check_state(path, s, o);
  if (steps > 0) o.steps = steps;
  if (o.steps < s.step)
    throw Error("--steps " + std::to_string(o.steps) + " is below the " + std::to_string(s.step) +
                " steps this run has already done");
  check_train_options(o);
  const env::EnvSpec spec = env::env_spec(o.env);

  const int threads = threads_option > 0 ? threads_option : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  algo::SacNLearner learner(learner_config(o, spec), pool);
  io::load_fields(f.file(), path, "learner", [&](StateVisitor& v) { learner.visit_state(v); });

  data::D4rlDataset rows;
  rows.rows = s.step;
  rows.obs_dim = spec.obs_dim;
  rows.act_dim = spec.act_dim;
  rows.nq = spec.nq;
  rows.nv = spec.nv;
  for (const BufferArray& a : kBufferArrays) {
    const std::string name = std::string("buffer.") + a.name;
    const auto n = static_cast<std::size_t>(s.step * a.row_width(rows));
    const io::Tensor& t = f.file().at(name, path);
    if (t.values.size() != n)
      throw Error(path + ": tensor '" + name + "' has " + std::to_string(t.values.size()) + " values, " +
                  std::to_string(s.step) + " steps of " + spec.name + " need " + std::to_string(n));
    std::vector<float>& values = f.file().tensors.find(name)->second.values;
    if (a.values) rows.*a.values = std::move(values);  // checksummed already; hundreds of MB
    else (rows.*a.flags).assign(values.begin(), values.end());
  }
  check_episode_ends(path, rows, s.episode);
  data::DatasetBuilder buffer(std::move(rows), o.steps);

  for (CheckpointRecord& rec : s.result.checkpoints) {
    rec.file = (dir / "policies" / io::step_file_name(rec.step)).string();
    if (!fs::exists(rec.file)) throw Error(path + ": the checkpoint policy " + rec.file + " it records is missing");
  }

  // Back to the files as they were at the state: later checkpoints are redone exactly.
  std::error_code ec;
  const auto log_size = fs::file_size(dir / "training_log.jsonl", ec);
  if (ec || static_cast<std::int64_t>(log_size) < s.log_bytes)
    throw Error((dir / "training_log.jsonl").string() + ": missing or shorter than the state records");
  if (io::rows_in_prefix((dir / "training_log.jsonl").string(), s.log_bytes) != static_cast<std::int64_t>(s.result.checkpoints.size()))
    throw Error(path + ": run.log_bytes = " + std::to_string(s.log_bytes) + " is not " +
                std::to_string(s.result.checkpoints.size()) + " whole lines of training_log.jsonl (one per checkpoint)");
  fs::resize_file(dir / "training_log.jsonl", static_cast<std::uintmax_t>(s.log_bytes));
  fs::remove(dir / "collect.json");
  fs::remove(dir / "selection.json");
  fs::remove(dir / "buffer.hdf5");
  io::remove_temporary_files(dir.string());
  io::remove_temporary_files((dir / "policies").string());
  for (const auto& entry : fs::directory_iterator(dir / "policies")) {
    long long step = 0;
    if (std::sscanf(entry.path().filename().c_str(), "step_%lld.safetensors", &step) == 1 && step > s.step)
      fs::remove(entry.path());
  }
  fs::remove(dir / "medium.safetensors");
  fs::remove(dir / "expert.safetensors");
  return run_collect(o, targets, dir, lock, learner, buffer, s, threads, progress, stop_requested);
}

}  // namespace edac::collect
