#include "sweep/status.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "sweep/slurm.h"
#include "io/json_number.h"

namespace edac::sweep {
namespace {

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string duration(double s) {
  if (!std::isfinite(s)) return "-";
  char b[48];
  const long long t = static_cast<long long>(s);
  if (t >= 3600) std::snprintf(b, sizeof b, "%lldh%02lldm", t / 3600, (t % 3600) / 60);
  else std::snprintf(b, sizeof b, "%lldm%02llds", t / 60, t % 60);
  return b;
}

}  // namespace

std::string StatusRow::state() const {
  // A run's lock is seen in this machine's /proc/locks only: one running on another node of a
  // cluster looks interrupted (or pending) from here, and Slurm's RUNNING tells it apart.
  const bool stopped = status.state == train::RunState::interrupted || status.state == train::RunState::not_started;
  if (stopped && slurm.rfind("RUNNING", 0) == 0) return "running";
  if (status.state == train::RunState::not_started) return "pending";
  return train::run_state_name(status.state);
}

std::vector<StatusRow> sweep_status(const Manifest& m) {
  const std::map<std::string, std::string> slurm = slurm_states(m);
  std::vector<StatusRow> rows;
  for (const ManifestRun& run : m.runs) {
    StatusRow row{run, train::read_run_status(run.run_dir), {}};
    if (const auto it = slurm.find(run.id); it != slurm.end()) row.slurm = it->second;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string status_table(const std::vector<StatusRow>& rows) {
  std::map<std::string, int> counts;
  std::size_t id_width = 2;
  for (const StatusRow& r : rows) id_width = std::max(id_width, r.run.id.size());
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s  %-11s  %9s  %7s  %7s  %8s  %9s  %s\n", static_cast<int>(id_width), "run",
                "state", "progress", "last", "best", "upd/s", "ETA", "slurm");
  out += line;
  for (const StatusRow& r : rows) {
    ++counts[r.state()];
    const train::RunStatus& s = r.status;
    const double percent = s.updates_planned > 0 ? 100.0 * static_cast<double>(s.updates_done) / s.updates_planned : NAN;
    std::snprintf(line, sizeof line, "%-*s  %-11s  %8s%%  %7s  %7s  %8s  %9s  %s\n", static_cast<int>(id_width),
                  r.run.id.c_str(), r.state().c_str(), fixed(percent, 1).c_str(), fixed(s.last_score, 1).c_str(),
                  fixed(s.best_score, 1).c_str(), fixed(s.updates_per_s, 1).c_str(), duration(s.eta_s()).c_str(),
                  r.slurm.empty() ? "-" : r.slurm.c_str());
    out += line;
    if (!s.reason.empty()) out += "    " + s.reason + "\n";
  }
  std::string summary;
  for (const auto& [state, n] : counts) summary += (summary.empty() ? "" : ", ") + std::to_string(n) + " " + state;
  return out + std::to_string(rows.size()) + " runs: " + summary + "\n";
}

nlohmann::json status_json(const std::vector<StatusRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const StatusRow& r : rows) {
    const train::RunStatus& s = r.status;
    out.push_back({{"id", r.run.id},
                   {"label", r.run.label},
                   {"run_dir", r.run.run_dir},
                   {"state", r.state()},
                   {"reason", s.reason},
                   {"pid", s.pid},
                   {"updates_done", s.updates_done},
                   {"updates_planned", s.updates_planned},
                   {"evaluations", s.evaluations},
                   {"last_score", io::json_number(s.last_score)},
                   {"best_score", io::json_number(s.best_score)},
                   {"updates_per_s", io::json_number(s.updates_per_s)},
                   {"eta_s", io::json_number(s.eta_s())},
                   {"slurm", r.slurm}});
  }
  return out;
}

}  // namespace edac::sweep
