#include "sweep/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/text.h"
#include "dashboard/figure.h"
#include "data/published_scores.h"
#include "io/safetensors.h"
#include "sweep/report_data.h"
#include "sweep/sweep_dir.h"
#include "train/run_status.h"

namespace edac::sweep {
namespace fs = std::filesystem;
using data::published_score;
using data::PublishedScore;
namespace {



std::string fixed(double v, int digits = 1) {
  if (!std::isfinite(v)) return "–";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string plus_minus(double mean, double std) {
  if (!std::isfinite(mean)) return "–";
  std::string s = fixed(mean);
  if (std::isfinite(std)) s += " ± " + fixed(std);
  return s;
}

// 500000 -> "500k", 3000000 -> "3M".
std::string short_count(long long n) {
  if (n >= 1000000 && n % 1000000 == 0) return std::to_string(n / 1000000) + "M";
  if (n >= 1000 && n % 1000 == 0) return std::to_string(n / 1000) + "k";
  return std::to_string(n);
}



// Keys that say nothing about the method: where, how fast, which seed.
bool descriptive(const std::string& key) {
  static const std::set<std::string> skip{"run_dir", "dataset", "data_dir", "threads", "eval_envs", "progress",
                                          "train_seed", "env_name", "keep_checkpoints", "checkpoint_every",
                                          "eval_seed", "num_epochs"};
  return !skip.count(key);
}

std::string default_group_key(const std::vector<train::RunStatus>& runs) {
  std::map<std::string, std::set<std::string>> values;
  for (const auto& r : runs)
    for (const auto& [k, v] : r.config_values) values[k].insert(v);
  if (values["algorithm"].size() > 1) return "algorithm";
  for (const auto& [k, v] : values)
    if (v.size() > 1 && descriptive(k)) return k;
  return "algorithm";
}

struct Group {
  std::vector<const RunRow*> runs;
  Stat last, best, last_k;
  double wall_s = NAN;
  long long min_updates = 0, max_updates = 0;
};

std::string cell_text(const Stat& s, const Group& g) {
  std::string t = plus_minus(s.mean, s.std);
  std::string updates = short_count(g.min_updates);
  if (g.max_updates != g.min_updates) updates += "–" + short_count(g.max_updates);
  return t + " (" + std::to_string(s.n) + (s.n == 1 ? " seed, " : " seeds, ") + updates + ")";
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

// A markdown table (header and rows of cells) also kept as cells for HTML.
struct Table {
  std::string title, note;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string markdown() const {
    std::string s = "## " + title + "\n\n";
    if (!note.empty()) s += note + "\n\n";
    s += "|";
    for (const auto& h : header) s += " " + h + " |";
    s += "\n|";
    for (std::size_t i = 0; i < header.size(); ++i) s += "---|";
    s += "\n";
    for (const auto& r : rows) {
      s += "|";
      for (const auto& c : r) s += " " + c + " |";
      s += "\n";
    }
    return s + "\n";
  }
  std::string html() const {
    std::string s = "<h2>" + html_escape(title) + "</h2>\n";
    if (!note.empty()) s += "<p>" + html_escape(note) + "</p>\n";
    s += "<table>\n<tr>";
    for (const auto& h : header) s += "<th>" + html_escape(h) + "</th>";
    s += "</tr>\n";
    for (const auto& r : rows) {
      s += "<tr>";
      for (const auto& c : r) s += "<td>" + html_escape(c) + "</td>";
      s += "</tr>\n";
    }
    return s + "</table>\n";
  }
};



std::vector<std::string> run_dirs_of(const std::vector<std::string>& inputs, std::vector<std::string>& notes) {
  std::vector<std::string> dirs;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (fs::exists(fs::path(input) / "manifest.json", ec)) {
      for (const ManifestRun& r : read_manifest(input).runs) dirs.push_back(r.run_dir);
    } else if (fs::exists(fs::path(input) / "config.yaml", ec)) {
      dirs.push_back(input);
    } else {
      throw Error(input + ": neither a sweep directory (manifest.json) nor a run directory (config.yaml)");
    }
  }
  std::set<std::string> seen;
  std::vector<std::string> unique;
  for (const std::string& d : dirs) {
    const std::string key = fs::weakly_canonical(d).string();
    if (seen.insert(key).second) unique.push_back(d);
    else notes.push_back(d + ": listed twice, counted once");
  }
  return unique;
}

}  // namespace

ReportResult write_report(const std::vector<std::string>& inputs, const ReportOptions& o) {
  std::set<std::string> formats;
  std::stringstream fin(o.formats);
  for (std::string f; std::getline(fin, f, ',');) {
    if (f != "md" && f != "csv" && f != "html")
      throw Error("--format: '" + printable(f) + "' is not one of md, csv, html");
    formats.insert(f);
  }
  if (formats.empty()) throw Error("--format: give at least one of md, csv, html");

  std::vector<std::string> notes;
  std::vector<train::RunStatus> statuses;
  for (const std::string& dir : run_dirs_of(inputs, notes)) {
    train::RunStatus s = train::read_run_status(dir);
    if (s.state == train::RunState::not_started) {
      notes.push_back(dir + ": not started, left out");
    } else if (s.state == train::RunState::unreadable) {
      notes.push_back(dir + ": unreadable (" + s.reason + "), left out");
    } else if (s.evaluations == 0) {
      notes.push_back(dir + ": no evaluation yet, left out");
    } else {
      if (s.state != train::RunState::finished)
        notes.push_back(dir + ": " + train::run_state_name(s.state) + " at update " + std::to_string(s.updates_done) +
                        " of " + std::to_string(s.updates_planned) + ", counted as it is");
      statuses.push_back(std::move(s));
    }
  }
  if (statuses.empty()) throw Error("no run with an evaluation among " + join(inputs));
  const std::string key = o.group_by.empty() ? default_group_key(statuses) : o.group_by;
  for (const auto& s : statuses)
    if (!s.config_values.count(key)) {
      std::vector<std::string> keys;
      for (const auto& [k, v] : s.config_values) keys.push_back(k);
      std::string message = "--group-by: '" + printable(key) + "' is not a config key of " + s.dir;
      if (const std::string near = nearest(key, keys); !near.empty()) message += "; did you mean '" + near + "'?";
      throw Error(message);
    }

  std::vector<RunRow> rows;
  for (auto& s : statuses) {
    RunRow r;
    r.task = data::published_task(s.config.env_name);
    r.group = s.config_values.at(key);
    std::vector<double> tail;
    for (std::size_t i = s.curve.size() > static_cast<std::size_t>(o.last_k) ? s.curve.size() - o.last_k : 0;
         i < s.curve.size(); ++i)
      tail.push_back(s.curve[i].score);
    r.mean_last_k = stat_of(tail).mean;
    r.status = std::move(s);
    rows.push_back(std::move(r));
  }
  std::set<std::string> tasks_set, groups_set, algorithms;
  std::map<std::pair<std::string, std::string>, Group> groups;
  for (const RunRow& r : rows) {
    tasks_set.insert(r.task);
    groups_set.insert(r.group);
    algorithms.insert(r.status.config.algorithm);
    groups[{r.task, r.group}].runs.push_back(&r);
  }
  // Numbers sort as numbers ("2" before "10").
  auto by_value = [](const std::string& a, const std::string& b) {
    char* ea = nullptr;
    char* eb = nullptr;
    const double da = std::strtod(a.c_str(), &ea), db = std::strtod(b.c_str(), &eb);
    if (!a.empty() && !b.empty() && *ea == 0 && *eb == 0) return da < db;
    return a < b;
  };
  std::vector<std::string> tasks(tasks_set.begin(), tasks_set.end());
  std::vector<std::string> group_values(groups_set.begin(), groups_set.end());
  std::sort(group_values.begin(), group_values.end(), by_value);
  for (auto& [k, g] : groups) {
    std::vector<double> last, best, lk, wall;
    g.min_updates = g.runs.front()->status.updates_done;
    g.max_updates = g.min_updates;
    for (const RunRow* r : g.runs) {
      last.push_back(r->status.last_score);
      best.push_back(r->status.best_score);
      lk.push_back(r->mean_last_k);
      wall.push_back(r->status.wall_s);
      g.min_updates = std::min(g.min_updates, r->status.updates_done);
      g.max_updates = std::max(g.max_updates, r->status.updates_done);
    }
    // A cell is seeds of one method: say so when its runs differ in more than the seed, or
    // repeat a seed (the same run reported twice, from two sweeps).
    std::set<std::string> differing;
    std::map<long long, int> seeds;
    for (const RunRow* r : g.runs) {
      ++seeds[r->status.config.train_seed];
      for (const auto& [name, value] : r->status.config_values) {
        if (!descriptive(name) || name == key) continue;
        const auto first = g.runs.front()->status.config_values.find(name);
        if (first == g.runs.front()->status.config_values.end() || first->second != value) differing.insert(name);
      }
    }
    const std::string cell = k.first + " / " + key + " " + k.second;
    if (!differing.empty())
      notes.push_back(cell + ": its runs differ in " + join({differing.begin(), differing.end()}) +
                      ", not only in the seed (--group-by another key to separate them)");
    for (const auto& [seed, count] : seeds)
      if (count > 1) notes.push_back(cell + ": train_seed " + std::to_string(seed) + " appears " + std::to_string(count) + " times");
    g.last = stat_of(last);
    g.best = stat_of(best);
    g.last_k = stat_of(lk);
    g.wall_s = stat_of(wall).mean;
  }
  // The published columns: per group when the groups are algorithms, else for the one algorithm.
  const bool groups_are_algorithms = key == "algorithm";
  auto published_for = [&](const std::string& group) -> std::string {
    if (groups_are_algorithms) return group;
    return algorithms.size() == 1 ? *algorithms.begin() : "";
  };

  std::vector<Table> tables;
  // Our columns, one per group; the published ones beside each algorithm's column when the
  // groups are algorithms, else once at the end for the runs' one algorithm.
  auto metric_table = [&](const std::string& title, const std::string& note, Stat Group::*field,
                          const std::vector<std::string>& sources) {
    auto source_name = [](const std::string& src) {
      return std::string(src == "paper" ? " (paper)" : src == "corl_last" ? " (CORL last)" : " (CORL best)");
    };
    Table t{title, note, {"task"}, {}};
    for (const std::string& g : group_values) {
      t.header.push_back(groups_are_algorithms ? g : key + " " + g);
      if (groups_are_algorithms)
        for (const std::string& src : sources) t.header.push_back(g + source_name(src));
    }
    const std::string single = published_for("");
    if (!groups_are_algorithms && !single.empty())
      for (const std::string& src : sources) t.header.push_back(single + source_name(src));
    for (const std::string& task : tasks) {
      std::vector<std::string> row{task};
      auto published = [&](const std::string& algorithm) {
        for (const std::string& src : sources) {
          const PublishedScore p = published_score(src, algorithm, task);
          row.push_back(plus_minus(p.mean, p.std));
        }
      };
      for (const std::string& g : group_values) {
        const auto it = groups.find({task, g});
        row.push_back(it == groups.end() ? "–" : cell_text(it->second.*field, it->second));
        if (groups_are_algorithms) published(g);
      }
      if (!groups_are_algorithms && !single.empty()) published(single);
      t.rows.push_back(std::move(row));
    }
    tables.push_back(std::move(t));
  };
  metric_table("Last: the final evaluation", "Normalised score, mean ± std over seeds (seeds, updates).", &Group::last,
               {"paper", "corl_last"});
  metric_table("Best: each seed's best evaluation", "As CORL's \"best\": the mean over seeds of each seed's best.",
               &Group::best, {"corl_best"});
  metric_table("Mean of the last " + std::to_string(o.last_k) + " evaluations",
               "Each seed's mean of its last " + std::to_string(o.last_k) + " evaluations, then mean ± std over seeds.",
               &Group::last_k, {});
  {
    Table t{"Wall time", "Mean training time per run.", {"task"}, {}};
    for (const std::string& g : group_values) t.header.push_back(key == "algorithm" ? g : key + " " + g);
    for (const std::string& task : tasks) {
      std::vector<std::string> row{task};
      for (const std::string& g : group_values) {
        const auto it = groups.find({task, g});
        const double w = it == groups.end() ? NAN : it->second.wall_s;
        row.push_back(!std::isfinite(w) ? "–" : w >= 3600 ? fixed(w / 3600, 2) + " h" : fixed(w / 60, 1) + " min");
      }
      t.rows.push_back(std::move(row));
    }
    tables.push_back(std::move(t));
  }

  ReportResult result;
  result.markdown = "# edac report: " + join(inputs) + "\n\nColumns: " + key + ". Published numbers: " +
                    "data/published-scores.json (the paper: 3M updates; CORL: 3M for SAC-N/EDAC, 1M for CQL/BC).\n\n";
  for (const Table& t : tables) result.markdown += t.markdown();
  if (!notes.empty()) {
    result.markdown += "Notes:\n\n";
    for (const std::string& n : notes) result.markdown += "- " + n + "\n";
  }

  const fs::path out(o.out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error("--out: cannot create '" + o.out_dir + "': " + ec.message());
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (out / name).string();
    io::write_file_atomically(path, text);
    result.files.push_back(path);
  };
  if (formats.count("md")) write("report.md", result.markdown);
  if (formats.count("html")) {
    std::string html = "<!doctype html>\n<meta charset=\"utf-8\">\n<title>edac report</title>\n<style>"
                       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}</style>\n";
    html += "<h1>edac report</h1>\n<p>Columns: " + html_escape(key) + ".</p>\n";
    for (const Table& t : tables) html += t.html();
    if (!notes.empty()) {
      html += "<h2>Notes</h2>\n<ul>\n";
      for (const std::string& n : notes) html += "<li>" + html_escape(n) + "</li>\n";
      html += "</ul>\n";
    }
    write("report.html", html);
  }
  if (formats.count("csv")) {
    std::string cells = "task,group_by,group,seeds,min_updates,max_updates,last_mean,last_std,best_mean,best_std,"
                        "last_k,last_k_mean,last_k_std,wall_s_mean,published_algorithm,paper_mean,paper_std,"
                        "corl_last_mean,corl_last_std,corl_best_mean,corl_best_std\n";
    for (const auto& [k, g] : groups) {
      const std::string alg = published_for(k.second);
      const PublishedScore p = published_score("paper", alg, k.first), cl = published_score("corl_last", alg, k.first),
                           cb = published_score("corl_best", alg, k.first);
      cells += csv_field(k.first) + "," + csv_field(key) + "," + csv_field(k.second) + "," + std::to_string(g.last.n) +
               "," + std::to_string(g.min_updates) + "," + std::to_string(g.max_updates) + "," + csv_number(g.last.mean) +
               "," + csv_number(g.last.std) + "," + csv_number(g.best.mean) + "," + csv_number(g.best.std) + "," +
               std::to_string(o.last_k) + "," + csv_number(g.last_k.mean) + "," + csv_number(g.last_k.std) + "," +
               csv_number(g.wall_s) + "," + csv_field(alg) + "," + csv_number(p.mean) + "," + csv_number(p.std) + "," +
               csv_number(cl.mean) + "," + csv_number(cl.std) + "," + csv_number(cb.mean) + "," + csv_number(cb.std) + "\n";
    }
    write("cells.csv", cells);
    std::string runs = "run_dir,task,group,algorithm,train_seed,state,updates,last,best,last_k_mean,wall_s\n";
    for (const RunRow& r : rows)
      runs += csv_field(r.status.dir) + "," + csv_field(r.task) + "," + csv_field(r.group) + "," +
              csv_field(r.status.config.algorithm) + "," + std::to_string(r.status.config.train_seed) + "," +
              train::run_state_name(r.status.state) + "," + std::to_string(r.status.updates_done) + "," +
              csv_number(r.status.last_score) + "," + csv_number(r.status.best_score) + "," +
              csv_number(r.mean_last_k) + "," + csv_number(r.status.wall_s) + "\n";
    write("runs.csv", runs);
  }

  // The tables' numbers as data (the dashboard's report page reads this, not the markdown).
  {
    nlohmann::json cells_json = nlohmann::json::array();
    auto stat_json = [](const Stat& st) { return nlohmann::json{{"mean", number(st.mean)}, {"std", number(st.std)}, {"n", st.n}}; };
    for (const auto& [k, g] : groups) {
      const std::string alg = published_for(k.second);
      nlohmann::json published = nlohmann::json::object();
      for (const char* src : {"paper", "corl_last", "corl_best"}) {
        const PublishedScore p = published_score(src, alg, k.first);
        published[src] = {{"mean", number(p.mean)}, {"std", number(p.std)}};
      }
      cells_json.push_back({{"task", k.first},
                            {"group", k.second},
                            {"last", stat_json(g.last)},
                            {"best", stat_json(g.best)},
                            {"last_k", stat_json(g.last_k)},
                            {"min_updates", g.min_updates},
                            {"max_updates", g.max_updates},
                            {"wall_s", number(g.wall_s)},
                            {"published_algorithm", alg},
                            {"published", published}});
    }
    nlohmann::json runs_json = nlohmann::json::array();
    for (const RunRow& r : rows)
      runs_json.push_back({{"run_dir", r.status.dir},
                           {"task", r.task},
                           {"group", r.group},
                           {"algorithm", r.status.config.algorithm},
                           {"train_seed", r.status.config.train_seed},
                           {"state", train::run_state_name(r.status.state)},
                           {"updates", r.status.updates_done},
                           {"last", number(r.status.last_score)},
                           {"best", number(r.status.best_score)},
                           {"last_k_mean", number(r.mean_last_k)},
                           {"wall_s", number(r.status.wall_s)}});
    write("report.json", nlohmann::json{{"kind", "edac-report"},
                                        {"inputs", inputs},
                                        {"group_by", key},
                                        {"last_k", o.last_k},
                                        {"cells", cells_json},
                                        {"runs", runs_json},
                                        {"notes", notes}}
                             .dump(1) + "\n");
  }

  // The figures through the project's one plotting path; without Node.js (or with a broken
  // install) the tables and the figure data above still stand, and the report says why.
  auto draw = [&](const std::string& name, const nlohmann::json& figure) {
    const std::string path = (out / name).string();
    try {
      dashboard::write_curve_figure(figure, path);
      result.files.push_back(path);
    } catch (const Error& e) {
      result.warnings.push_back(name + " not drawn: " + e.what());
    }
  };
  write_figure_data(rows, key, write, draw);
  return result;
}

}  // namespace edac::sweep
