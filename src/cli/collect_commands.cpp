// edac collect train / dataset: make D4RL-style datasets on our environments (online SAC runs
// that checkpoint behaviour policies, then datasets from those policies).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/command.h"
#include "cli/common.h"
#include "cli/stop_signals.h"
#include "collect/collect.h"
#include "core/error.h"
#include "env/environment.h"
#include "nn/gemm.h"

namespace edac::cli {
namespace {

struct CollectTrainArgs {
  collect::CollectTrainOptions options;
  std::string hidden = "256,256";
  std::string precision = "fp32";
  std::string resume;
  double medium_return = 0, expert_return = 0;
  // Given-or-not is what matters for these, so they are kept to ask count().
  CLI::Option* env = nullptr;
  CLI::Option* steps = nullptr;
  CLI::Option* out = nullptr;
  CLI::Option* threads = nullptr;
  CLI::Option* medium_return_option = nullptr;
  CLI::Option* expert_return_option = nullptr;
  std::vector<CLI::Option*> fixed_by_the_run;  // cannot change on --resume
};

void print_checkpoint(const collect::CheckpointRecord& c) {
  std::printf("step %9lld  eval return %10.2f  normalised %7.2f\n", static_cast<long long>(c.step), c.eval_return,
              c.normalized_score);
  std::fflush(stdout);
}

bool collect_stop_requested() { return stop_signal() != 0; }

constexpr const char* kMediumReturnHelp =
    "Data return (sampled actions) the medium policy is chosen nearest to (default: D4RL's <env>-medium-v2 file's mean)";
constexpr const char* kExpertReturnHelp =
    "Data return the expert policy is chosen nearest to (default: D4RL's <env>-expert-v2 file's mean)";

void print_progress_line(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

void print_choice(const char* kind, const collect::PolicyChoice& c) {
  std::printf("%s: step %lld, data return %.1f (normalised %.1f) over %d episodes; target %.1f (normalised %.1f)%s\n",
              kind, static_cast<long long>(c.chosen.step), c.chosen.mean_return, c.chosen.normalized_score,
              c.chosen.episodes, c.target_return, c.target_normalized,
              c.within_tolerance ? "" : "  -- NOT within the tolerance: no checkpoint came closer");
}

int report_selection(const collect::Selection& s, const std::string& dir) {
  print_choice("medium", s.medium);
  print_choice("expert", s.expert);
  std::printf("run directory: %s (medium.safetensors, expert.safetensors, selection.json)\n", dir.c_str());
  return 0;
}

int report_collect_train(const collect::CollectTrainResult& r, const std::string& dir) {
  if (r.interrupted) {
    std::printf("stopped at step %lld (state saved); edac collect train --resume %s continues exactly\n",
                static_cast<long long>(r.steps_done), dir.c_str());
    return 128 + stop_signal();
  }
  std::printf("trained in %.0f s; policies chosen by the return of the data they make:\n", r.seconds);
  report_selection(r.selection, dir);
  std::printf("(also policies/, buffer.hdf5, training_log.jsonl)\n");
  return 0;
}

collect::SelectTargets targets_of(const CollectTrainArgs& a) {
  collect::SelectTargets t;
  if (a.medium_return_option->count() > 0) t.medium_return = a.medium_return;
  if (a.expert_return_option->count() > 0) t.expert_return = a.expert_return;
  return t;
}

int run_collect_train(const CollectTrainArgs& a) {
  if (!a.resume.empty()) {
    for (const CLI::Option* option : a.fixed_by_the_run)
      if (option->count() > 0)
        throw Error("--resume continues a run as it was started; " + option->get_name() +
                    " cannot be changed (only --steps and --threads can)");
    if (a.env->count() > 0 || a.out->count() > 0)
      throw Error("--resume takes the run directory; do not also give an env or --out");
    const std::int64_t steps = a.steps->count() > 0 ? a.options.steps : 0;
    const int threads = a.threads->count() > 0 ? a.options.threads : 0;
    take_stop_signals_on_own_thread();
    return report_collect_train(collect::resume_collect_train(a.resume, steps, threads, targets_of(a), print_checkpoint,
                                                              collect_stop_requested),
                                a.resume);
  }
  if (a.env->count() == 0) throw Error("collect train: the env is required (or --resume DIR)");
  if (a.out->count() == 0) throw Error("collect train: --out is required");
  collect::CollectTrainOptions options = a.options;
  options.hidden = parse_int_list(a.hidden, "--hidden");
  options.precision = nn::parse_precision(a.precision);
  take_stop_signals_on_own_thread();
  return report_collect_train(collect::collect_train(options, targets_of(a), print_checkpoint, collect_stop_requested),
                              options.out_dir);
}

int run_collect_dataset(const collect::CollectDatasetOptions& o) {
  const auto r = collect::collect_dataset(o);
  std::printf("%s: %s-%s, %lld rows, %lld complete episodes, mean return %.2f\n", o.out.c_str(), o.env.c_str(),
              o.kind.c_str(), static_cast<long long>(r.rows), static_cast<long long>(r.episodes), r.mean_return);
  return 0;
}

void add_collect_train(CLI::App& collect_cmd, Commands& out) {
  auto a = std::make_shared<CollectTrainArgs>();
  collect::CollectTrainOptions& o = a->options;
  CLI::App* cmd = collect_cmd.add_subcommand("train", "Online SAC (N = 2, rlkit settings), checkpointing policies");
  a->env = cmd->add_option("env", o.env, "halfcheetah, hopper or walker2d");
  a->steps = cmd->add_option("--steps", o.steps, "Env steps (one update each)")->capture_default_str()->check(positive());
  a->out = cmd->add_option("--out", o.out_dir, "Run directory (must not exist unless --overwrite)");
  a->threads = cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str();
  a->fixed_by_the_run = {
      cmd->add_option("--seed", o.seed, "Seed")->capture_default_str()->check(non_negative()),
      cmd->add_option("--start-steps", o.start_steps, "Uniform-random warm-up steps")->capture_default_str()->check(non_negative()),
      cmd->add_option("--buffer-size", o.buffer_size, "Replay capacity: updates sample from the newest this many transitions (rlkit's 1e6)")->capture_default_str()->check(positive()),
      cmd->add_option("--checkpoint-every", o.checkpoint_every, "Steps between evaluated checkpoints")->capture_default_str()->check(positive()),
      cmd->add_option("--state-every", o.state_every, "Steps between saved states for --resume (at the next episode end)")->capture_default_str()->check(positive()),
      cmd->add_option("--eval-episodes", o.eval_episodes, "Episodes per evaluation")->capture_default_str()->check(positive()),
      cmd->add_option("--dataset-rows", o.select_dataset_rows, "Rows of the datasets by which the final choice of medium and expert is made (collect select --dataset-rows)")->capture_default_str()->check(CLI::Range(std::int64_t{2}, std::int64_t{1} << 40)),
      cmd->add_option("--hidden", a->hidden, "Hidden sizes of actor and critics")->capture_default_str(),
      cmd->add_option("--precision", a->precision, "GEMM inputs of the SAC updates: fp32 or bf16 (about 2x faster where the CPU has AVX512_BF16 or AMX)")
          ->capture_default_str()->check(precision_choice())};
  // Their defaults depend on the env, so only given values replace them.
  a->medium_return_option = cmd->add_option("--medium-return", a->medium_return, kMediumReturnHelp);
  a->expert_return_option = cmd->add_option("--expert-return", a->expert_return, kExpertReturnHelp);
  a->fixed_by_the_run.push_back(cmd->add_flag("--overwrite", o.overwrite, "Replace an existing run directory"));
  cmd->add_option("--resume", a->resume, "Continue the run in this directory from its last saved state, exactly (with --steps: to that many steps)");
  cmd->footer("SIGINT/SIGTERM save the state at the end of the current episode and stop (exit 130/143); "
              "edac collect train --resume DIR continues exactly.");
  out.push_back({cmd, [a] { return run_collect_train(*a); }});
}

void add_collect_select(CLI::App& collect_cmd, Commands& out) {
  auto o = std::make_shared<collect::SelectOptions>();
  auto medium = std::make_shared<double>(0), expert = std::make_shared<double>(0);
  CLI::App* cmd = collect_cmd.add_subcommand("select", "Choose a collect train run's medium and expert policies by the return of the data they make");
  cmd->add_option("run", o->run_dir, "A finished collect train directory")->required();
  CLI::Option* medium_option = cmd->add_option("--medium-return", *medium, kMediumReturnHelp);
  CLI::Option* expert_option = cmd->add_option("--expert-return", *expert, kExpertReturnHelp);
  cmd->add_option("--episodes", o->episodes, "Episodes per checkpoint (sampled actions)")->capture_default_str()->check(positive());
  cmd->add_option("--finalists", o->finalists, "Checkpoints nearest each target, estimated again by the dataset each makes")->capture_default_str()->check(positive());
  cmd->add_option("--dataset-rows", o->dataset_rows, "Rows of that dataset (as collect dataset --size)")->capture_default_str()->check(CLI::Range(std::int64_t{2}, std::int64_t{1} << 40));
  cmd->add_option("--dataset-seed", o->dataset_seed, "Seed of that dataset (as collect dataset --seed)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the first estimates' episodes")->capture_default_str()->check(non_negative());
  cmd->add_option("--threads", o->threads, "Threads (0 = all cores); the result does not depend on it")->capture_default_str();
  out.push_back({cmd, [o, medium, expert, medium_option, expert_option] {
                   if (medium_option->count() > 0) o->targets.medium_return = *medium;
                   if (expert_option->count() > 0) o->targets.expert_return = *expert;
                   return report_selection(collect::select_policies(*o, print_progress_line), o->run_dir);
                 }});
}

void add_collect_dataset(CLI::App& collect_cmd, Commands& out) {
  auto o = std::make_shared<collect::CollectDatasetOptions>();
  CLI::App* cmd = collect_cmd.add_subcommand("dataset", "Write one D4RL-style dataset");
  cmd->add_option("env", o->env, "halfcheetah, hopper or walker2d")->required();
  cmd->add_option("kind", o->kind, "random, medium, expert, medium-expert, medium-replay, full-replay")->required();
  cmd->add_option("--out", o->out, "Output HDF5 file (must not exist unless --overwrite)")->required();
  CLI::Option* size = cmd->add_option("--size", o->size, "Rows (medium-expert: twice this)")->capture_default_str()->check(positive());
  CLI::Option* seed = cmd->add_option("--seed", o->seed, "Seed (medium-expert: its expert half uses seed + 1)")
                          ->capture_default_str()->check(non_negative());
  cmd->add_option("--medium-policy", o->medium_policy, "Actor file of the medium policy (default: the shipped policies/<env>/medium.safetensors)");
  cmd->add_option("--expert-policy", o->expert_policy, "Actor file of the expert policy (default: the shipped policies/<env>/expert.safetensors)");
  cmd->add_option("--run", o->run_dir, "A collect train directory (replay kinds)");
  cmd->add_option("--envs", o->num_envs, "Parallel env copies (0 = all cores); the data does not depend on it")->capture_default_str();
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing file");
  out.push_back({cmd, [o, size, seed] {
                   // A replay file is its run's buffer, made by that run's seed: nothing to choose.
                   if ((o->kind == "medium-replay" || o->kind == "full-replay") && (size->count() > 0 || seed->count() > 0))
                     throw Error(std::string(size->count() > 0 ? "--size" : "--seed") + " does not apply to " +
                                 o->kind + ": the file is the --run's buffer, by the run's own seed");
                   return run_collect_dataset(*o);
                 }});
}

}  // namespace

void add_collect_commands(CLI::App& root, Commands& out) {
  CLI::App* collect_cmd = root.add_subcommand("collect", "Make D4RL-style datasets on our environments");
  collect_cmd->require_subcommand(1);
  add_collect_train(*collect_cmd, out);
  add_collect_select(*collect_cmd, out);
  add_collect_dataset(*collect_cmd, out);
}

}  // namespace edac::cli
