// `edac sweep status`: every run of a sweep with its state, progress, scores, rate and ETA
// (train::read_run_status) and, for runs submitted to Slurm, the scheduler's state.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sweep/sweep_dir.h"

namespace edac::sweep {

struct StatusRow {
  ManifestRun run;
  train::RunStatus status;
  std::string slurm;  // "RUNNING 12_3"; empty: never submitted to Slurm
  std::string state() const;  // pending, running, finished, interrupted, failed, unreadable
};

std::vector<StatusRow> sweep_status(const Manifest& m);
std::string status_table(const std::vector<StatusRow>& rows);
nlohmann::json status_json(const std::vector<StatusRow>& rows);

}  // namespace edac::sweep
