// What online SAC and dataset synthesis share: D4RL's marking of episode ends, a step hook
// that records rows, the output checks and the metadata every file gets.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "data/transitions.h"
#include "env/rollout.h"
#include "io/run_lock.h"

namespace edac::collect {

// Refuses an existing file (or non-empty directory) unless `overwrite`; creates the folders.
void prepare_output(const std::filesystem::path& path, bool is_dir, bool overwrite);

// D4RL's marking (collect_data.py): a timeout at the step limit, even if the robot fell on
// it; otherwise a terminal when the env terminated. An unstable simulation is cut like a timeout.
void mark(const env::StepResult& r, int steps_in_episode, int max_steps, bool& terminal, bool& timeout);

// A step hook that appends each step to `rows` with D4RL's marking.
env::StepHook record_rows(data::DatasetBuilder& rows, int max_episode_steps);

std::map<std::string, std::string> base_metadata(const std::string& env, const std::string& kind, std::uint64_t seed);

// collect.json, which a finished `collect train` run writes last.
nlohmann::json read_summary(const std::filesystem::path& run);

// select_policies with the run's summary given, which it writes as collect.json with the
// chosen steps: collect train's last step, so that a run killed while choosing has no
// collect.json yet and resumes (and chooses) again. `lock` is the run directory's, held by the
// caller; it is checked again before the choice is written (the estimates take minutes).
struct SelectOptions;
struct Selection;
Selection select_and_summarize(const SelectOptions& options, nlohmann::json summary, const io::RunDirectoryLock& lock,
                               const std::function<void(const std::string&)>& progress = {});

}  // namespace edac::collect
