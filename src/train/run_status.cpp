#include "train/run_status.h"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <algorithm>
#include <mutex>
#include <memory>
#include <map>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "io/run_lock.h"
#include "train/checkpoint.h"

namespace edac::train {
namespace fs = std::filesystem;

double RunStatus::eta_s() const {
  if (state != RunState::running || !(updates_per_s > 0)) return NAN;
  return static_cast<double>(updates_planned - updates_done) / updates_per_s;
}


namespace {

// What was read of one file: which file (device and inode), how many bytes, the last bytes of
// that prefix (to see that it is still the same text), and the rows of its complete lines.
struct ReadRows {
  dev_t device = 0;
  ino_t inode = 0;
  std::size_t bytes = 0;  // up to and including the last complete line's newline
  std::string tail;       // the last bytes of that prefix
  std::shared_ptr<const std::vector<nlohmann::json>> rows;
};
constexpr std::size_t kTailBytes = 256;
std::mutex read_rows_lock;
std::map<std::string, ReadRows> read_rows;

// The rows of the complete lines of `text`, appended to `rows`; the bytes those lines take.
std::size_t parse_complete_lines(const std::string& text, std::vector<nlohmann::json>& rows) {
  std::size_t start = 0;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    nlohmann::json row = nlohmann::json::parse(text.begin() + static_cast<long>(start),
                                               text.begin() + static_cast<long>(end), nullptr, false);
    if (row.is_object()) rows.push_back(std::move(row));
  }
  return start;
}

}  // namespace

std::shared_ptr<const std::vector<nlohmann::json>> read_complete_jsonl_rows(const std::string& path) {
  static const auto none = std::make_shared<const std::vector<nlohmann::json>>();
  std::ifstream in(path, std::ios::binary);
  struct stat st {};
  if (!in || ::stat(path.c_str(), &st) != 0) {
    std::lock_guard<std::mutex> hold(read_rows_lock);
    read_rows.erase(path);
    return none;
  }
  ReadRows known;
  {
    std::lock_guard<std::mutex> hold(read_rows_lock);
    if (const auto it = read_rows.find(path); it != read_rows.end()) known = it->second;
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  // The same file, no shorter, with the same text at the end of what was read: only the rest
  // is new. (A resumed run cuts its files back and writes the same rows again.)
  bool extend = known.rows && known.device == st.st_dev && known.inode == st.st_ino && size >= known.bytes;
  if (extend && !known.tail.empty()) {
    std::string tail(known.tail.size(), '\0');
    in.seekg(static_cast<std::streamoff>(known.bytes - known.tail.size()));
    extend = static_cast<bool>(in.read(tail.data(), static_cast<std::streamsize>(tail.size()))) && tail == known.tail;
  }
  if (extend && size == known.bytes) return known.rows;
  const std::size_t from = extend ? known.bytes : 0;
  in.clear();
  in.seekg(static_cast<std::streamoff>(from));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::vector<nlohmann::json> added;
  const std::size_t consumed = parse_complete_lines(text, added);
  if (extend && consumed == 0) return known.rows;  // only a line being written: nothing new yet
  ReadRows now;
  now.device = st.st_dev;
  now.inode = st.st_ino;
  auto rows = std::make_shared<std::vector<nlohmann::json>>();
  if (extend) *rows = *known.rows;
  rows->insert(rows->end(), std::make_move_iterator(added.begin()), std::make_move_iterator(added.end()));
  now.bytes = from + consumed;
  // The last bytes of everything read so far.
  const std::string joined = (extend ? known.tail : std::string()) + text.substr(0, now.bytes - from);
  now.tail = joined.substr(joined.size() - std::min(joined.size(), kTailBytes));
  now.rows = rows;
  std::lock_guard<std::mutex> hold(read_rows_lock);
  read_rows[path] = now;
  return now.rows;
}

namespace {

std::shared_ptr<const std::vector<nlohmann::json>> complete_rows(const fs::path& path) {
  return read_complete_jsonl_rows(path.string());
}

double number_at(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : NAN;
}

void read_config(const fs::path& dir, RunStatus& s) {
  // Read once: the config and each key's text come from the same bytes.
  const std::string path = (dir / "config.yaml").string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read config file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  std::vector<std::string> notes;
  apply_yaml(s.config, text.str(), path, notes);
  s.config_values = config_value_texts(text.str());
  s.updates_planned = static_cast<long long>(s.config.num_epochs) * s.config.num_updates_on_epoch;
}

void read_progress(const fs::path& dir, RunStatus& s) {
  for (const nlohmann::json& row : *complete_rows(dir / kMetricsJsonlFile)) {
    s.epochs_done = static_cast<int>(number_at(row, "epoch"));
    s.updates_done = static_cast<long long>(number_at(row, "updates"));
    const double score = number_at(row, "normalized_score");
    if (std::isfinite(score)) {
      ++s.evaluations;
      s.curve.push_back({s.epochs_done, s.updates_done, score});
      s.last_score = score;
      if (!(score <= s.best_score)) {  // the first score, or a higher one
        s.best_score = score;
        s.best_epoch = s.epochs_done;
      }
    }
  }
  const auto timing = complete_rows(dir / kTimingFile);
  if (!timing->empty()) {
    s.updates_per_s = number_at(timing->back(), "updates_per_s");
    s.wall_s = number_at(timing->back(), "wall_s");
  }
}

// summary.json's status, which a run writes at every evaluation ("running") and when it stops;
// a run killed (SIGKILL, an OOM kill, a lost node) left "running", the status of an earlier
// stop, or none.
void read_summary(const fs::path& dir, RunStatus& s) {
  const fs::path path = dir / kSummaryFile;
  if (!fs::exists(path)) {
    s.state = RunState::interrupted;
    s.reason = "killed: no summary.json";
    return;
  }
  std::ifstream in(path, std::ios::binary);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  const auto status = j.is_object() ? j.find("status") : j.end();
  if (status == j.end() || !status->is_string()) {
    s.state = RunState::unreadable;
    s.reason = path.string() + ": not a summary (no \"status\")";
    return;
  }
  const std::string name = status->get<std::string>();
  const std::optional<RunState> written = written_run_state(name);
  if (!written) {
    s.state = RunState::unreadable;
    s.reason = path.string() + ": unknown status '" + name + "'";
    return;
  }
  const long long updates = j.value("updates", -1LL);
  const bool stopped = *written == RunState::finished || *written == RunState::interrupted;
  if (updates > s.updates_done && stopped) s.updates_done = updates;
  if (*written == RunState::failed) {
    s.state = RunState::failed;
  } else if (*written == RunState::finished && updates == s.updates_done) {
    // A finished run extended later (--resume --num-epochs) and killed before its next summary
    // is not finished: its metrics went past the summary.
    s.state = s.updates_done >= s.updates_planned ? RunState::finished : RunState::interrupted;
    if (s.state == RunState::interrupted) s.reason = "extended to " + std::to_string(s.config.num_epochs) + " epochs";
  } else if (*written == RunState::interrupted && updates == s.updates_done) {
    s.state = RunState::interrupted;
  } else if (stopped) {
    s.state = RunState::interrupted;
    s.reason = "killed: metrics past summary.json";
  } else {  // running, and no process holds its lock
    s.state = RunState::interrupted;
    s.reason = "killed while running";
  }
}

}  // namespace

RunStatus read_run_status(const std::string& dir) {
  RunStatus s;
  s.dir = dir;
  const fs::path d(dir);
  std::error_code ec;
  if (!fs::is_directory(d, ec) || !fs::exists(d / "config.yaml", ec)) return s;  // not started
  try {
    read_config(d, s);
    read_progress(d, s);
    s.pid = io::run_lock_holder(dir);
    if (s.pid != 0)
      s.state = RunState::running;
    else
      read_summary(d, s);
  } catch (const std::exception& e) {
    s.state = RunState::unreadable;
    s.reason = e.what();
  }
  return s;
}

}  // namespace edac::train
