// The dashboard's JSON API, apart from HTTP: each function reads the runs root afresh (runs
// change while they train) and answers with a status, a content type and a body. Nothing here
// writes anywhere.
//   GET /api/runs                           the runs table, and the metrics and group keys there are
//   GET /api/curves?metric=M[&group_by=K][&run=ID...]   curve data (curves.h); no run: every run
//   POST /api/curves {"metric": M, "group_by": K, "runs": [ID...]}   the same, for more runs than a URL holds
//   GET /api/pose?env=E[&JOINT=RADIANS...]  the robot posed by MuJoCo (pose.h)
//   GET /api/rollout?run=ID[&checkpoint=NAME][&seed=S]  one episode of a checkpoint (rollout_view.h)
//   GET /api/critics?run=ID[&checkpoint=NAME][&row=R][&dim=D]   every critic along one action dimension
//   GET /api/sweeps                         the sweep and report folders under the root (reports.h)
//   GET /api/report?id=ID                   a report's tables and figures (reports.h)
//   GET /files/RUN_ID/FILE                  a file of a run (run_files.h), else 404
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "train/run_status.h"

namespace edac::dashboard {

struct Response {
  Response() = default;
  Response(int status_code, std::string type, std::string content, std::string file_path = {})
      : status(status_code), content_type(std::move(type)), body(std::move(content)), file(std::move(file_path)) {}
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string file;  // when set, the body is this file, streamed (a run's checkpoint can be large)
};

// {"root": ..., "runs": [run_row...], "metrics": [...], "group_keys": [...]}
Response runs_response(const std::string& root);

// 400 with {"error": ..., "valid": [...]} for an unknown metric, group key or run id.
Response curves_response(const std::string& root, const std::string& metric, const std::string& group_by,
                         const std::vector<std::string>& run_ids);

// `angles`: joint name -> its value as text (radians). 400 for an unknown env or joint, or a
// value that is not a finite number.
Response pose_response(const std::string& env_name, const std::map<std::string, std::string>& angles);

// `checkpoint`: a file name in the run's checkpoints/ (default best.safetensors, else the
// newest). 400 for an unknown run or a bad seed, 404 for a checkpoint that is not there.
Response rollout_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                          const std::string& seed);

// What a rollout request names, checked as rollout_response checks it; or the error response.
// The rollout viewer's video (rollout_video.h) plays the same episode from it.
struct RolloutTarget {
  train::RunStatus run;
  std::string checkpoint_path;
  std::uint64_t seed = 0;
};
std::variant<RolloutTarget, Response> rollout_target(const std::string& root, const std::string& run_id,
                                                     const std::string& checkpoint, const std::string& seed);

// The critics panel (critics_panel.h) of a run's checkpoint: `row` and `dim` default to 0.
// 400 for a bad number, row, dimension, or a checkpoint without critics.
Response critics_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                          const std::string& row, const std::string& dim);

// {"sweeps": [...]} (reports.h's sweep_list).
Response sweeps_response(const std::string& root);

// The report in folder `id` (reports.h's report_view); 400 with the valid ids for an unknown
// one, 400 naming the file for one that is not edac report's.
Response report_response(const std::string& root, const std::string& id);

// {"error": message} with `status`: for the server's own routes.
Response error_json(int status, const std::string& message);

// A run's file (run_files.h) to stream, or 404.
Response file_response(const std::string& root, const std::string& relative);

}  // namespace edac::dashboard
