// A run's state: what summary.json's "status" records (a run writes running, finished,
// interrupted or failed) and what edac sweep status, the dashboard and edac report show (also
// not started and unreadable), one spelling of each for the writer and every reader.
#pragma once
#include <optional>
#include <string_view>

namespace edac::train {

enum class RunState {
  not_started,  // no config.yaml yet (a sweep's run that was never started)
  running,      // training: written at each evaluation; read as such only while a process holds the lock
  finished,     // summary.json says finished
  interrupted,  // stopped before its last epoch (SIGINT, SIGTERM, a time limit, or killed)
  failed,       // summary.json says failed (a non-finite update)
  unreadable,   // config.yaml or summary.json cannot be read; `reason` says why
};

inline const char* run_state_name(RunState state) {
  switch (state) {
    case RunState::not_started: return "not started";
    case RunState::running: return "running";
    case RunState::finished: return "finished";
    case RunState::interrupted: return "interrupted";
    case RunState::failed: return "failed";
    case RunState::unreadable: return "unreadable";
  }
  return "unreadable";
}

// The state a summary.json "status" names: one of the four a run writes; nullopt otherwise.
inline std::optional<RunState> written_run_state(std::string_view status) {
  for (RunState s : {RunState::running, RunState::finished, RunState::interrupted, RunState::failed})
    if (status == run_state_name(s)) return s;
  return std::nullopt;
}

}  // namespace edac::train
