// The rollout viewer's data: a checkpoint's deterministic policy run for one episode through the
// one rollout loop (env::rollout), with the robot's side view (pose.h) after every step, the
// reward, and the critic ensemble's min / mean / max Q of each (state, action) taken.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "train/run_status.h"

namespace edac::dashboard {

// {"env", "checkpoint", "seed", "dt", "return", "length", "normalized_score",
//  "geoms": [{"name", "body", "radius"}], "joint_names": [...],
//  "frames": [{"geoms": [x1, z1, x2, z2, ...], "joints": [x, z, ...]}],   one per step
//  "steps": [{"t", "reward", "q_min", "q_mean", "q_max"}],                  Q null when unknown
//  "q_note": why there are no Q values, or ""}
// The episode is episode 0 of `seed`, the one `edac eval --seed S` and `edac render --seed S`
// play first. The env is the run's (config.yaml's env_name). Throws edac::Error for a checkpoint that cannot
// be read as a policy (actor file format, policy/actor_file.h).
nlohmann::json rollout_view(const train::RunStatus& run, const std::string& checkpoint_path, std::uint64_t seed);

}  // namespace edac::dashboard
