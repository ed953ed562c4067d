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
#include "sweep/report_cells.h"
#include "sweep/report_data.h"
#include "sweep/sweep_dir.h"
#include "train/run_status.h"
#include "io/json_number.h"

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




// "27.1 ± 1.1 (2 seeds, 500k)"; one seed has no ±.
std::string cell_text(const Stat& s, const ReportCell& c) {
  return plus_minus(s.mean, s.std) + " (" + std::to_string(s.n) + (s.n == 1 ? " seed, " : " seeds, ") +
         short_count(c.at_updates) + ")";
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
  std::string id, title, note;  // id: "last", "best", "last_k", "wall" (report.json, the dashboard)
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
  const GroupBy group_by = group_by_of(o.group_by, statuses);
  const std::string key = group_by.text();

  std::vector<RunRow> rows;
  for (auto& s : statuses) {
    RunRow r;
    r.task = data::published_task(s.config.env_name);
    r.group = group_by.value_of(s);
    std::vector<double> scores;
    for (const train::Evaluation& e : s.curve) scores.push_back(e.score);
    r.mean_last_k = mean_of_last(scores, o.last_k);
    r.status = std::move(s);
    rows.push_back(std::move(r));
  }
  const ReportCells table = make_cells(rows, group_by, o.last_k, notes);
  const std::vector<std::string>& tasks = table.tasks;
  const std::vector<std::string>& group_values = table.groups;
  std::set<std::string> algorithms;
  for (const RunRow& r : rows) algorithms.insert(r.status.config.algorithm);
  // The published columns: beside each group's column when the groups are algorithms (or one
  // of the keys is), else once at the end for the runs' one algorithm.
  const bool beside_each =
      std::find(group_by.keys.begin(), group_by.keys.end(), "algorithm") != group_by.keys.end();
  const std::string single = !beside_each && algorithms.size() == 1 ? *algorithms.begin() : "";
  auto published_for = [&](const std::string& group) { return beside_each ? table.algorithm_of(group) : single; };

  std::vector<Table> tables;
  // Our columns, one per group, with the published ones beside each or once at the end.
  auto metric_table = [&](const std::string& id, const std::string& title, const std::string& note,
                          Stat ReportCell::*field, const std::vector<std::string>& sources) {
    auto source_name = [](const std::string& src) {
      return std::string(src == "paper" ? " (paper)" : src == "corl_last" ? " (CORL last)" : " (CORL best)");
    };
    Table t{id, title, note, {"task"}, {}};
    for (const std::string& g : group_values) {
      t.header.push_back(group_by.column(g));
      if (beside_each)
        for (const std::string& src : sources) t.header.push_back(group_by.column(g) + source_name(src));
    }
    if (!single.empty())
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
        const ReportCell* c = table.find(task, g);
        row.push_back(c ? cell_text(c->*field, *c) : "–");
        if (beside_each) published(published_for(g));
      }
      if (!single.empty()) published(single);
      t.rows.push_back(std::move(row));
    }
    tables.push_back(std::move(t));
  };
  metric_table("last", "Last: the final evaluation",
               "Normalised score, mean ± std over seeds (population std, as CORL's), with the seeds and the updates "
               "every seed is taken up to (the shortest seed's last evaluation).",
               &ReportCell::last, {"paper", "corl_last"});
  metric_table("best", "Best: each seed's best evaluation", "As CORL's \"best\": the mean over seeds of each seed's best.",
               &ReportCell::best, {"corl_best"});
  metric_table("last_k", "Mean of the last " + std::to_string(o.last_k) + " evaluations",
               "Each seed's mean of its last " + std::to_string(o.last_k) + " evaluations, then mean ± std over seeds.",
               &ReportCell::last_k, {});
  {
    Table t{"wall", "Wall time", "Mean training time per run.", {"task"}, {}};
    for (const std::string& g : group_values) t.header.push_back(group_by.column(g));
    for (const std::string& task : tasks) {
      std::vector<std::string> row{task};
      for (const std::string& g : group_values) {
        const ReportCell* c = table.find(task, g);
        const double w = c ? c->wall_s : NAN;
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
    std::string cells = "task,group_by,group,seeds,at_updates,max_updates,last_mean,last_std,best_mean,best_std,"
                        "last_k,last_k_mean,last_k_std,wall_s_mean,published_algorithm,paper_mean,paper_std,"
                        "corl_last_mean,corl_last_std,corl_best_mean,corl_best_std\n";
    for (const ReportCell& g : table.cells) {
      const std::string alg = published_for(g.group);
      const PublishedScore p = published_score("paper", alg, g.task), cl = published_score("corl_last", alg, g.task),
                           cb = published_score("corl_best", alg, g.task);
      cells += csv_field(g.task) + "," + csv_field(key) + "," + csv_field(g.group) + "," + std::to_string(g.last.n) +
               "," + std::to_string(g.at_updates) + "," + std::to_string(g.max_updates) + "," + csv_number(g.last.mean) +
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
    auto stat_json = [](const Stat& st) { return nlohmann::json{{"mean", io::json_number(st.mean)}, {"std", io::json_number(st.std)}, {"n", st.n}}; };
    for (const ReportCell& g : table.cells) {
      const std::string alg = published_for(g.group);
      nlohmann::json published = nlohmann::json::object();
      for (const char* src : {"paper", "corl_last", "corl_best"}) {
        const PublishedScore p = published_score(src, alg, g.task);
        published[src] = {{"mean", io::json_number(p.mean)}, {"std", io::json_number(p.std)}};
      }
      cells_json.push_back({{"task", g.task},
                            {"group", g.group},
                            {"last", stat_json(g.last)},
                            {"best", stat_json(g.best)},
                            {"last_k", stat_json(g.last_k)},
                            {"at_updates", g.at_updates},
                            {"max_updates", g.max_updates},
                            {"wall_s", io::json_number(g.wall_s)},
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
                           {"last", io::json_number(r.status.last_score)},
                           {"best", io::json_number(r.status.best_score)},
                           {"last_k_mean", io::json_number(r.mean_last_k)},
                           {"wall_s", io::json_number(r.status.wall_s)}});
    // The tables as report.md shows them, so that the dashboard's report page shows the same.
    nlohmann::json tables_json = nlohmann::json::array();
    for (const Table& t : tables)
      tables_json.push_back({{"id", t.id}, {"title", t.title}, {"note", t.note}, {"header", t.header}, {"rows", t.rows}});
    write("report.json", nlohmann::json{{"kind", "edac-report"},
                                        {"inputs", inputs},
                                        {"group_by", key},
                                        {"last_k", o.last_k},
                                        {"tables", tables_json},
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
  write_figure_data(rows, group_by, write, draw);
  return result;
}

}  // namespace edac::sweep
