#include "dashboard/reports.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/text.h"
#include "dashboard/curves.h"

namespace edac::dashboard {
namespace fs = std::filesystem;

namespace {

struct Folder {
  std::string id;
  fs::path dir;
  bool manifest = false, report = false;
};

// Folders holding manifest.json or report.json, searched as find_runs searches: symlinks not
// followed, run folders not entered, no deeper than any sweep nests.
std::vector<Folder> find_folders(const std::string& root, const std::vector<IndexedRun>& runs) {
  std::set<std::string> run_dirs;
  for (const IndexedRun& r : runs) run_dirs.insert(r.dir);
  const fs::path base(root);
  std::vector<Folder> found;
  auto consider = [&](const fs::path& dir) {
    std::error_code ec;
    Folder f{folder_id(base, dir), dir, fs::is_regular_file(dir / "manifest.json", ec), fs::is_regular_file(dir / "report.json", ec)};
    if (f.manifest || f.report) found.push_back(std::move(f));
  };
  std::error_code ec;
  if (run_dirs.count(base.string()) || !fs::is_directory(base, ec)) return found;
  consider(base);
  fs::recursive_directory_iterator it(base, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    if (it->is_symlink(ec) || !it->is_directory(ec)) continue;
    if (it.depth() > 16 || run_dirs.count(it->path().string())) {
      it.disable_recursion_pending();
      continue;
    }
    consider(it->path());
  }
  std::sort(found.begin(), found.end(), [](const Folder& a, const Folder& b) { return a.id < b.id; });
  return found;
}

// The run_dir of each run in the folder's manifest.json (none when it has no readable manifest).
std::vector<std::string> manifest_run_dirs(const Folder& f) {
  std::vector<std::string> dirs;
  if (!f.manifest) return dirs;
  std::error_code ec;
  if (fs::file_size(f.dir / "manifest.json", ec) > (64u << 20) || ec) return dirs;
  std::ifstream in(f.dir / "manifest.json", std::ios::binary);
  const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("runs") || !m["runs"].is_array()) return dirs;
  for (const nlohmann::json& r : m["runs"])
    if (r.is_object() && r.contains("run_dir") && r["run_dir"].is_string()) {
      const std::string dir = r["run_dir"].get<std::string>();
      if (!dir.empty() && dir.front() != '/' && dir.find("..") == std::string::npos) dirs.push_back(dir);
    }
  return dirs;
}

bool under(const std::string& id, const std::string& folder_id) {
  return folder_id == "." || id == folder_id || id.rfind(folder_id + "/", 0) == 0;
}

// A file of the report folder as JSON: a regular file, inside the folder after symlinks are
// resolved, of a size a report has. Throws BadReportRequest naming the file and the problem.
nlohmann::json read_json(const Folder& folder, const std::string& name) {
  const std::string where = (folder.id == "." ? std::string() : folder.id + "/") + name;
  std::error_code ec;
  const fs::path real = fs::canonical(folder.dir / name, ec);
  const fs::path dir = fs::canonical(folder.dir, ec);
  if (ec || real.parent_path() != dir || !fs::is_regular_file(real, ec)) throw BadReportRequest(where + ": not a file of the report");
  if (fs::file_size(real, ec) > (64u << 20)) throw BadReportRequest(where + ": larger than any report (64 MiB)");
  std::ifstream in(real, std::ios::binary);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) throw BadReportRequest(where + ": not JSON (a report being written, or damaged)");
  return j;
}

bool is_text(const nlohmann::json& j, const char* key) { return j.contains(key) && j[key].is_string(); }

// The learning-curve figures of the report, rebuilt from curves.json as edac report drew them:
// one figure per task, a group per series, the published scores of the task's algorithms.
nlohmann::json figures_of(const nlohmann::json& report, const nlohmann::json& curves, std::vector<std::string>& notes) {
  std::map<std::string, std::set<std::string>> algorithms;               // task -> algorithms
  std::map<std::pair<std::string, std::string>, nlohmann::json> run_ids;  // (task, group) -> run dirs
  for (const nlohmann::json& r : report["runs"]) {
    if (!r.is_object() || !is_text(r, "task") || !is_text(r, "group")) continue;
    if (is_text(r, "algorithm")) algorithms[r["task"].get<std::string>()].insert(r["algorithm"].get<std::string>());
    auto& ids = run_ids[{r["task"].get<std::string>(), r["group"].get<std::string>()}];
    if (ids.is_null()) ids = nlohmann::json::array();
    if (is_text(r, "run_dir")) ids.push_back(r["run_dir"]);
  }
  std::vector<std::string> tasks;
  std::map<std::string, nlohmann::json> groups;  // task -> the figure's groups
  for (const nlohmann::json& s : curves["series"]) {
    if (!s.is_object() || !is_text(s, "task") || !is_text(s, "group") || !s.contains("points") || !s["points"].is_array()) {
      notes.push_back("curves.json: a series without task, group and points, left out");
      continue;
    }
    const std::string task = s["task"].get<std::string>(), group = s["group"].get<std::string>();
    nlohmann::json points = nlohmann::json::array();
    for (const nlohmann::json& p : s["points"])
      if (p.is_object() && p.contains("update") && p["update"].is_number() && p.contains("mean") && p["mean"].is_number() &&
          p.contains("std") && p["std"].is_number() && p.contains("n") && p["n"].is_number())
        points.push_back(p);
    if (!groups.count(task)) {
      tasks.push_back(task);
      groups[task] = nlohmann::json::array();
    }
    const std::string key = is_text(s, "group_by") ? s["group_by"].get<std::string>() : std::string();
    const auto ids = run_ids.find({task, group});
    const std::string name = is_text(s, "name") ? s["name"].get<std::string>() : key.empty() ? group : key + "=" + group;
    groups[task].push_back({{"name", name},
                            {"runs", ids == run_ids.end() ? nlohmann::json::array() : ids->second},
                            {"points", points}});
  }
  nlohmann::json figures = nlohmann::json::array();
  for (const std::string& task : tasks)
    figures.push_back({{"task", task},
                       {"data", {{"metric", "normalized_score"},
                                 {"group_by", report.value("group_by", nlohmann::json())},
                                 {"groups", groups[task]},
                                 {"references", published_references(task, algorithms[task])}}}});
  return figures;
}

}  // namespace

nlohmann::json sweep_list(const std::string& root, const std::vector<IndexedRun>& runs) {
  const std::vector<Folder> folders = find_folders(root, runs);
  nlohmann::json list = nlohmann::json::array();
  for (const Folder& f : folders) {
    nlohmann::json states = nlohmann::json::object();
    int count = 0;
    for (const IndexedRun& r : runs)
      if (r.id != "." && under(r.id, f.id)) {
        ++count;
        const std::string state = train::run_state_name(r.status.state);
        states[state] = states.value(state, 0) + 1;
      }
    // A sweep's runs that have no folder yet are pending, as edac sweep status counts them: the
    // manifest lists every run (run_dir relative to the sweep).
    for (const std::string& run_dir : manifest_run_dirs(f)) {
      std::error_code ec;
      if (fs::exists(f.dir / run_dir, ec)) continue;
      ++count;
      states["pending"] = states.value("pending", 0) + 1;
    }
    std::vector<std::string> reports;
    for (const Folder& g : folders)
      if (g.report && under(g.id, f.id)) reports.push_back(g.id);
    nlohmann::json entry = {{"id", f.id}, {"manifest", f.manifest}, {"report", f.report}, {"runs", count}, {"states", states},
                            {"reports", reports}};
    // When the report was last written: the page fetches it again when this changes.
    std::error_code ec;
    if (f.report)
      entry["report_time"] = std::to_string(fs::last_write_time(f.dir / "report.json", ec).time_since_epoch().count());
    list.push_back(std::move(entry));
  }
  return {{"sweeps", list}};
}

nlohmann::json report_view(const std::string& root, const std::vector<IndexedRun>& runs, const std::string& id) {
  const std::vector<Folder> folders = find_folders(root, runs);
  std::vector<std::string> valid;
  for (const Folder& f : folders)
    if (f.report) valid.push_back(f.id);
  const auto folder = std::find_if(folders.begin(), folders.end(), [&](const Folder& f) { return f.report && f.id == id; });
  if (folder == folders.end()) {
    std::string message = "no report '" + printable(id) + "' under the runs folder";
    if (const std::string near = nearest(id, valid); !near.empty()) message += "; did you mean '" + near + "'?";
    message += valid.empty() ? std::string(" (none: edac report SWEEP --out SWEEP/report makes one)") : " (valid: " + join(valid) + ")";
    throw BadReportRequest(message, valid);
  }
  const nlohmann::json report = read_json(*folder, "report.json");
  if (!report.is_object() || !is_text(report, "kind") || report["kind"] != "edac-report" || !report.contains("cells") || !report["cells"].is_array() ||
      !report.contains("runs") || !report["runs"].is_array())
    throw BadReportRequest(id + "/report.json: not a report of edac report (no \"kind\": \"edac-report\" with cells and runs)");
  std::vector<std::string> notes;
  nlohmann::json figures = nlohmann::json::array();
  try {
    const nlohmann::json curves = read_json(*folder, "curves.json");
    if (!curves.is_object() || !is_text(curves, "kind") || curves["kind"] != "edac-report-curves" || !curves.contains("series") ||
        !curves["series"].is_array())
      notes.push_back("curves.json: not edac report's curve data, no figures");
    else
      figures = figures_of(report, curves, notes);
  } catch (const BadReportRequest& e) {
    notes.push_back(std::string(e.what()) + ", no figures");
  }
  return {{"id", id}, {"report", report}, {"figures", figures}, {"notes", notes}};
}

}  // namespace edac::dashboard
