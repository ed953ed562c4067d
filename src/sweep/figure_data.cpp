// The data behind edac report's figures, for the project's one plotting path (the dashboard,
// edac plot) to draw: learning curves per group with mean ± std across seeds, and the final
// score against N, eta and batch size. Also the statistics and CSV helpers reports share.
#include <cstdio>
#include <map>
#include <set>

#include "sweep/report_data.h"

namespace edac::sweep {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void write_figure_data(const std::vector<RunRow>& rows, const std::string& key,
                       const std::function<void(const std::string&, const std::string&)>& write,
                       const std::function<void(const std::string&, const nlohmann::json&)>& draw) {
  std::map<std::pair<std::string, std::string>, std::vector<const RunRow*>> groups;
  std::set<std::string> tasks;
  for (const RunRow& r : rows) {
    groups[{r.task, r.group}].push_back(&r);
    tasks.insert(r.task);
  }
  // Figure data. Curves: per (task, group), the seeds' scores at each evaluated update.
  nlohmann::json curves = nlohmann::json::array();
  std::string curves_csv = "task,group_by,group,updates,mean,std,n\n";
  for (const auto& [k, runs_of_group] : groups) {
    std::map<long long, std::vector<double>> at;
    for (const RunRow* r : runs_of_group)
      for (const train::Evaluation& e : r->status.curve) at[e.updates].push_back(e.score);
    const nlohmann::json points = dashboard::band_points(at);
    for (const nlohmann::json& p : points) {
      const double mean = p["mean"].is_number() ? p["mean"].get<double>() : NAN;
      const double std = p["std"].is_number() ? p["std"].get<double>() : NAN;
      curves_csv += csv_field(k.first) + "," + csv_field(key) + "," + csv_field(k.second) + "," +
                    std::to_string(p["update"].get<long long>()) + "," + csv_number(mean) + "," + csv_number(std) + "," +
                    std::to_string(p["n"].get<int>()) + "\n";
    }
    curves.push_back({{"task", k.first}, {"group_by", key}, {"group", k.second}, {"points", points}});
  }
  // Each task's figure, in the plotting path's own format.
  for (const std::string& task : tasks) {
    nlohmann::json groups_json = nlohmann::json::array();
    std::set<std::string> algorithms;
    for (const nlohmann::json& c : curves) {
      if (c["task"] != task) continue;
      nlohmann::json ids = nlohmann::json::array();
      for (const RunRow* r : groups[{task, c["group"].get<std::string>()}]) {
        ids.push_back(r->status.dir);
        algorithms.insert(r->status.config.algorithm);
      }
      groups_json.push_back({{"name", key + "=" + c["group"].get<std::string>()}, {"runs", ids}, {"points", c["points"]}});
    }
    draw("curves-" + task + ".svg", {{"metric", "normalized_score"},
                                     {"group_by", key},
                                     {"groups", groups_json},
                                     {"references", dashboard::published_references(task, algorithms)}});
  }
  // Final score against each of num_critics, eta and batch_size that varies within a task,
  // one series per algorithm.
  nlohmann::json versus = nlohmann::json::array();
  std::string versus_csv = "task,x_key,x,algorithm,last_mean,last_std,best_mean,best_std,n\n";
  for (const std::string x_key : {"num_critics", "eta", "batch_size"}) {
    for (const std::string& task : tasks) {
      std::map<std::string, std::map<std::string, std::vector<const RunRow*>>> series;  // algorithm -> x -> runs
      std::set<std::string> xs;
      for (const RunRow& r : rows) {
        if (r.task != task) continue;
        const auto it = r.status.config_values.find(x_key);
        if (it == r.status.config_values.end()) continue;
        series[r.status.config.algorithm][it->second].push_back(&r);
        xs.insert(it->second);
      }
      if (xs.size() < 2) continue;
      for (const auto& [alg, by_x] : series) {
        nlohmann::json points = nlohmann::json::array();
        for (const auto& [x, runs] : by_x) {
          std::vector<double> last, best;
          for (const RunRow* r : runs) {
            last.push_back(r->status.last_score);
            best.push_back(r->status.best_score);
          }
          const Stat l = stat_of(last), b = stat_of(best);
          points.push_back({{"x", x}, {"last_mean", number(l.mean)}, {"last_std", number(l.std)},
                            {"best_mean", number(b.mean)}, {"best_std", number(b.std)}, {"n", l.n}});
          versus_csv += csv_field(task) + "," + x_key + "," + csv_field(x) + "," + csv_field(alg) + "," +
                        csv_number(l.mean) + "," + csv_number(l.std) + "," + csv_number(b.mean) + "," +
                        csv_number(b.std) + "," + std::to_string(l.n) + "\n";
        }
        versus.push_back({{"task", task}, {"x_key", x_key}, {"algorithm", alg}, {"points", points}});
      }
    }
  }
  write("curves.json", nlohmann::json{{"kind", "edac-report-curves"},
                                      {"y", "normalized_score"},
                                      {"x", "update"},
                                      {"band", "std across seeds"},
                                      {"series", curves}}
                           .dump(1) + "\n");
  write("curves.csv", curves_csv);
  write("final_vs.json", nlohmann::json{{"kind", "edac-report-final-vs"}, {"series", versus}}.dump(1) + "\n");
  write("final_vs.csv", versus_csv);
}

}  // namespace edac::sweep
