#include "sweep/sweep_dir.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/text.h"
#include "io/safetensors.h"
#include "train/train.h"

namespace edac::sweep {
namespace fs = std::filesystem;
namespace {

std::string run_dir_of(const std::string& sweep_dir, const std::string& id) {
  return (fs::path(sweep_dir) / "runs" / id).string();
}

nlohmann::json resources_json(const Resources& r) {
  return {{"cpus_per_run", r.cpus_per_run}, {"mem_mb", r.mem_mb},       {"mem", r.mem_text},
          {"time_minutes", r.time_minutes}, {"time", r.time_text},      {"partition", r.partition},
          {"account", r.account},           {"qos", r.qos},             {"sbatch", r.sbatch}};
}

Resources resources_from(const nlohmann::json& j) {
  Resources r;
  r.cpus_per_run = j.at("cpus_per_run").get<int>();
  r.mem_mb = j.at("mem_mb").get<long long>();
  r.mem_text = j.at("mem").get<std::string>();
  r.time_minutes = j.at("time_minutes").get<long long>();
  r.time_text = j.at("time").get<std::string>();
  r.partition = j.at("partition").get<std::string>();
  r.account = j.at("account").get<std::string>();
  r.qos = j.at("qos").get<std::string>();
  r.sbatch = j.at("sbatch").get<std::vector<std::string>>();
  return r;
}

}  // namespace

std::string default_sweep_dir(const SweepSpec& spec) { return (fs::path("runs") / spec.name).string(); }

void check_existing_runs(const SweepSpec& spec, const std::string& sweep_dir) {
  for (const Cell& cell : spec.cells) {
    const train::RunStatus s = train::read_run_status(run_dir_of(sweep_dir, cell.id));
    if (s.state == train::RunState::not_started || s.state == train::RunState::unreadable) continue;
    if (train::config_fingerprint(s.config) == cell.fingerprint) {
      // The data is not in the id (a path differs from machine to machine), so a run trained on
      // another file than the cell now names would be skipped or resumed on its old data.
      if (s.config.dataset != cell.config.dataset || s.config.data_dir != cell.config.data_dir) {
        auto named = [](const train::TrainConfig& c) {
          return !c.dataset.empty() ? "dataset " + c.dataset
                                    : "the file of " + c.env_name + (c.data_dir.empty() ? "" : " in " + c.data_dir);
        };
        throw Error(s.dir + ": this run was trained on " + named(s.config) + ", but cell " + std::to_string(cell.index) +
                    " (" + cell.label + ") of " + spec.path + " gives " + named(cell.config) +
                    "; a run's scores belong to its data: choose another sweep directory (--dir) for the new data, "
                    "or, if it is the same file moved, set dataset in " + s.dir + "/config.yaml to its new path");
      }
      continue;
    }
    train::TrainConfig wanted = cell.config;
    train::resolve_defaults(wanted);
    throw Error(s.dir + ": this run directory holds another config than cell " + std::to_string(cell.index) + " (" +
                cell.label + ") of " + spec.path + ": " + join(train::config_differences(s.config, wanted)) +
                " (config.yaml's value first); move it away or choose another sweep directory (--dir)");
  }
}

Manifest manifest_of(const SweepSpec& spec, const std::string& sweep_dir) {
  Manifest m;
  m.dir = fs::absolute(sweep_dir).lexically_normal().string();
  m.name = spec.name;
  m.resources = spec.resources;
  for (const Cell& cell : spec.cells) {
    ManifestRun r;
    r.id = cell.id;
    r.label = cell.label;
    r.fingerprint = cell.fingerprint;
    r.run_dir = run_dir_of(m.dir, cell.id);
    r.config_file = (fs::path(m.dir) / "configs" / (cell.id + ".yaml")).string();
    r.num_epochs = cell.config.num_epochs;
    m.runs.push_back(std::move(r));
  }
  return m;
}

Manifest write_sweep_dir(const SweepSpec& spec, const std::string& sweep_dir) {
  const Manifest m = manifest_of(spec, sweep_dir);
  std::error_code ec;
  fs::create_directories(fs::path(m.dir) / "configs", ec);
  if (ec) throw Error("cannot create sweep directory '" + m.dir + "': " + ec.message());
  fs::create_directories(fs::path(m.dir) / "runs", ec);
  fs::create_directories(fs::path(m.dir) / "logs", ec);
  io::write_file_atomically((fs::path(m.dir) / "sweep.yaml").string(), spec.text);
  nlohmann::json runs = nlohmann::json::array();
  for (std::size_t i = 0; i < spec.cells.size(); ++i) {
    const Cell& cell = spec.cells[i];
    const ManifestRun& r = m.runs[i];
    train::TrainConfig c = cell.config;
    c.run_dir = r.run_dir;
    io::write_file_atomically(r.config_file, "# " + spec.name + ", cell " + std::to_string(cell.index) + ": " +
                                                 cell.label + "\n" + train::to_yaml(c));
    nlohmann::json keys = nlohmann::json::object();
    for (const auto& [k, v] : cell.keys) keys[k] = v;
    runs.push_back({{"id", r.id},
                    {"label", r.label},
                    {"keys", keys},
                    {"fingerprint", r.fingerprint},
                    {"run_dir", "runs/" + r.id},
                    {"config", "configs/" + r.id + ".yaml"},
                    {"num_epochs", r.num_epochs}});
  }
  const nlohmann::json j{{"name", spec.name},
                         {"sweep_file", "sweep.yaml"},
                         {"submitted_from", spec.path},
                         {"edac_version", EDAC_VERSION},
                         {"resources", resources_json(spec.resources)},
                         {"runs", runs}};
  io::write_file_atomically((fs::path(m.dir) / "manifest.json").string(), j.dump(2) + "\n");
  return m;
}

Manifest read_manifest(const std::string& sweep_dir) {
  const fs::path path = fs::path(sweep_dir) / "manifest.json";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(sweep_dir + ": not a sweep directory (no manifest.json; edac sweep SWEEP.yaml makes one)");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  Manifest m;
  m.dir = fs::absolute(sweep_dir).lexically_normal().string();
  try {
    m.name = j.at("name").get<std::string>();
    m.resources = resources_from(j.at("resources"));
    for (const auto& r : j.at("runs")) {
      ManifestRun run;
      run.id = r.at("id").get<std::string>();
      run.label = r.at("label").get<std::string>();
      run.fingerprint = r.at("fingerprint").get<std::string>();
      run.run_dir = (fs::path(m.dir) / r.at("run_dir").get<std::string>()).lexically_normal().string();
      run.config_file = (fs::path(m.dir) / r.at("config").get<std::string>()).lexically_normal().string();
      run.num_epochs = r.at("num_epochs").get<int>();
      if (run.id.empty() || run.id.find('/') != std::string::npos) throw Error("run id '" + printable(run.id) + "'");
      m.runs.push_back(std::move(run));
    }
  } catch (const std::exception& e) {
    throw Error(path.string() + ": not a manifest edac wrote (" + e.what() + ")");
  }
  return m;
}

const char* action_name(Action action) {
  switch (action) {
    case Action::finished: return "finished";
    case Action::running: return "running";
    case Action::failed: return "failed";
    case Action::unreadable: return "unreadable";
    case Action::start: return "start";
    case Action::restart: return "restart";
    case Action::resume: return "resume";
    case Action::extend: return "extend";
  }
  return "unreadable";
}

bool needs_training(Action a) {
  return a == Action::start || a == Action::restart || a == Action::resume || a == Action::extend;
}

RunPlan plan_run(const ManifestRun& run) {
  RunPlan p;
  p.status = train::read_run_status(run.run_dir);
  using S = train::RunState;
  switch (p.status.state) {
    case S::not_started: {
      // A directory without config.yaml: edac train was killed between making it and writing
      // its config, so it holds nothing but the lock and the run starts over in it (--overwrite).
      // Anything more (checkpoints of a copy that stopped before config.yaml) is left alone.
      std::error_code ec;
      p.action = fs::exists(run.run_dir, ec) ? Action::restart : Action::start;
      if (p.action == Action::restart)
        for (const auto& entry : fs::directory_iterator(run.run_dir, ec))
          if (entry.path().filename() != ".lock") {
            p.action = Action::unreadable;
            p.status.state = S::unreadable;
            p.status.reason = run.run_dir + " holds " + entry.path().filename().string() +
                              " but no config.yaml (a partial copy?); nothing in it is removed: move it away, or "
                              "copy its config.yaml, to train this run";
            break;
          }
      break;
    }
    case S::running: p.action = Action::running; break;
    case S::failed: p.action = Action::failed; break;
    case S::unreadable: p.action = Action::unreadable; break;
    case S::finished:
      p.action = p.status.config.num_epochs < run.num_epochs ? Action::extend : Action::finished;
      break;
    case S::interrupted:
      p.action = train::newest_checkpoint(run.run_dir).empty() ? Action::restart : Action::resume;
      if (p.action == Action::resume && p.status.config.num_epochs < run.num_epochs) p.action = Action::extend;
      break;
  }
  return p;
}

std::vector<std::string> train_arguments(const ManifestRun& run, const RunPlan& plan) {
  switch (plan.action) {
    case Action::start: return {"train", "--config", run.config_file, "--progress", "lines"};
    case Action::restart: return {"train", "--config", run.config_file, "--progress", "lines", "--overwrite"};
    case Action::resume: return {"train", "--resume", run.run_dir, "--progress", "lines"};
    case Action::extend:
      return {"train", "--resume", run.run_dir, "--progress", "lines", "--num_epochs", std::to_string(run.num_epochs)};
    default: throw Error("internal: no training for a run that is " + std::string(action_name(plan.action)));
  }
}

}  // namespace edac::sweep
