// The data behind edac report's figures, for the project's one plotting path (the dashboard,
// edac plot) to draw: learning curves per group with mean ± std across seeds, and the final
// score against N, eta and batch size. Also the statistics and CSV helpers reports share.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include "sweep/report_data.h"
#include "io/json_number.h"

namespace edac::sweep {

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

std::string short_count(long long n) {
  if (n >= 1000000 && n % 1000000 == 0) return std::to_string(n / 1000000) + "M";
  if (n >= 1000 && n % 1000 == 0) return std::to_string(n / 1000) + "k";
  return std::to_string(n);
}

void write_figure_data(const std::vector<RunRow>& rows, const GroupBy& group_by,
                       const std::function<void(const std::string&, const std::string&)>& write,
                       const std::function<void(const std::string&, const nlohmann::json&)>& draw) {
  const std::string key = group_by.text();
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
    curves.push_back({{"task", k.first},
                      {"group_by", key},
                      {"group", k.second},
                      {"name", group_by.figure_name(k.second)},
                      {"points", points}});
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
      groups_json.push_back({{"name", c["name"]}, {"runs", ids}, {"points", c["points"]}});
    }
    draw("curves-" + task + ".svg", {{"metric", "normalized_score"},
                                     {"group_by", key},
                                     {"groups", groups_json},
                                     {"references", dashboard::published_references(task, algorithms)}});
  }
  // Final score against each of num_critics, eta and batch_size that varies within a task: one
  // series per algorithm and values of the other method keys that vary there (an N ablation
  // run at two etas is two series, not one pooled over eta), x in numeric order.
  nlohmann::json versus = nlohmann::json::array();
  std::string versus_csv = "task,x_key,x,series,algorithm,last_mean,last_std,best_mean,best_std,n\n";
  for (const std::string x_key : {"num_critics", "eta", "batch_size"}) {
    for (const std::string& task : tasks) {
      std::vector<const RunRow*> of_task;
      std::map<std::string, std::set<std::string>> values;
      for (const RunRow& r : rows) {
        if (r.task != task || !r.status.config_values.count(x_key)) continue;
        of_task.push_back(&r);
        for (const auto& [k, v] : r.status.config_values) values[k].insert(v);
      }
      if (values[x_key].size() < 2) continue;
      std::vector<std::string> others;  // the other method keys that vary within the task
      for (const auto& [k, v] : values)
        if (k != x_key && k != "algorithm" && describes_method(k) && v.size() > 1) others.push_back(k);
      struct Series {
        std::string algorithm;
        std::map<std::string, std::vector<const RunRow*>, decltype(&value_less)> by_x{value_less};
      };
      std::map<std::string, Series> series;  // name -> its points' runs
      for (const RunRow* r : of_task) {
        std::string name = r->status.config.algorithm;
        for (const std::string& k : others) name += " " + k + "=" + r->status.config_values.at(k);
        Series& s = series[name];
        s.algorithm = r->status.config.algorithm;
        s.by_x[r->status.config_values.at(x_key)].push_back(r);
      }
      for (const auto& [name, s] : series) {
        nlohmann::json points = nlohmann::json::array();
        for (const auto& [x, runs] : s.by_x) {
          std::vector<double> last, best;
          for (const RunRow* r : runs) {
            last.push_back(r->status.last_score);
            best.push_back(r->status.best_score);
          }
          const Stat l = stat_of(last), b = stat_of(best);
          char* end = nullptr;
          const double x_number = std::strtod(x.c_str(), &end);
          points.push_back({{"x", *end == 0 && !x.empty() ? nlohmann::json(x_number) : nlohmann::json(x)},
                            {"last_mean", io::json_number(l.mean)}, {"last_std", io::json_number(l.n > 1 ? l.std : NAN)},
                            {"best_mean", io::json_number(b.mean)}, {"best_std", io::json_number(b.n > 1 ? b.std : NAN)}, {"n", l.n}});
          versus_csv += csv_field(task) + "," + x_key + "," + csv_field(x) + "," + csv_field(name) + "," +
                        csv_field(s.algorithm) + "," + csv_number(l.mean) + "," + csv_number(l.n > 1 ? l.std : NAN) +
                        "," + csv_number(b.mean) + "," + csv_number(b.n > 1 ? b.std : NAN) + "," +
                        std::to_string(l.n) + "\n";
        }
        versus.push_back({{"task", task}, {"x_key", x_key}, {"series", name}, {"algorithm", s.algorithm},
                          {"points", points}});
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
