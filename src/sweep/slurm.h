// The Slurm backend. edac does not schedule: it writes one batch script per submission, a job
// array with one task per unfinished run (CPUs, memory, time, partition, account and qos from
// the sweep file; --requeue; --signal=B:TERM@120), and hands it to sbatch. Each task runs
// `edac sweep task`, which looks at its run when it starts (new, interrupted, finished) and
// trains it in that process, so that Slurm's TERM (time limit, preemption, scontrol requeue)
// reaches the training loop exactly once and it checkpoints. A task stopped by its time
// limit requeues itself; Slurm requeues preempted and requeued ones.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "sweep/sweep_dir.h"
#include "train/train.h"

namespace edac::sweep {

// sbatch, sinfo and the partition's limits, checked before anything is written: sbatch missing
// from PATH, a cpus_per_run / mem / time above what the cluster's nodes or partition allow.
void check_slurm_resources(const Resources& resources);

// The batch script of one submission (the task list file holds one run id per line).
std::string batch_script(const Manifest& m, const std::string& edac_binary, const std::string& tasks_file,
                         int tasks, int max_parallel);

// One submission, planned without writing anything: the runs that are neither finished,
// running nor queued by an earlier submission of this sweep (slurm/jobs.jsonl and squeue),
// in task order, and the batch script that runs them. `max_parallel` > 0 limits the array's
// running tasks (%K).
struct SlurmPlan {
  std::vector<std::string> runs;     // run ids, in task order; empty: nothing to submit
  std::vector<std::string> skipped;  // "id: finished", "id: queued as job 12_3 PENDING", ...
  std::string tasks_file, script_file, script;
};
SlurmPlan plan_slurm(const Manifest& m, const std::string& edac_binary, int max_parallel);

// `sbatch --test-only` on the plan's script (a copy in a temporary file outside the sweep):
// throws edac::Error with sbatch's words when Slurm would refuse the job.
void test_with_sbatch(const SlurmPlan& plan);

// Writes the plan's task list and script, submits it, records the job in slurm/jobs.jsonl and
// returns its id. Throws with sbatch's output when it fails (nothing is recorded then).
std::string submit_slurm(const Manifest& m, const SlurmPlan& plan);

// An array task as squeue and sacct name it: "12_3", or tasks not started yet, "12_[1-3,5%2]"
// (%2: the array's limit on tasks at once). Empty `tasks` for any other name (a job that is not
// an array, text that is not a task name).
struct ArrayTasks {
  std::string job_id;
  std::vector<std::size_t> tasks;
};
ArrayTasks parse_array_tasks(const std::string& name);

// The newest Slurm state of each run this sweep submitted, from sacct where the cluster keeps
// accounting (ended jobs too, after squeue has forgotten them), then squeue (queued, running):
// run id -> "PENDING 12_3", "RUNNING 12_3", "COMPLETED 12_3", "CANCELLED 12_3".
std::map<std::string, std::string> slurm_states(const Manifest& m);

// scancel of this sweep's jobs still queued or running. Returns the job ids cancelled.
std::vector<std::string> cancel_slurm(const Manifest& m);

// What `edac sweep task` runs: line `index` (0-based, $SLURM_ARRAY_TASK_ID) of `tasks_file`,
// planned and trained in this process. A run finished or running elsewhere does nothing.
train::TrainResult run_task(const std::string& sweep_dir, const std::string& tasks_file, int index,
                            const train::TrainHooks& hooks);

// After an interrupted task: under Slurm with under 3 minutes of its time limit left (the
// --signal warning), `scontrol requeue` of this task so that it continues.
void requeue_if_out_of_time(const std::function<void(const std::string&)>& message);

}  // namespace edac::sweep
