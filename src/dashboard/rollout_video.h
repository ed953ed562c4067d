// The rollout viewer's video (GET /api/rollout/video): the episode /api/rollout plays, rendered
// by MuJoCo with edac render's code into a temporary folder (never into the run) and kept, so
// that a browser's range requests while it plays or seeks, and a second click, do not render
// it again. One render at a time: each takes a core for seconds (about 12 s for 1000 steps),
// on a machine whose cores usually train.
#pragma once
#include <string>

#include "dashboard/api.h"

namespace edac::dashboard {

// 200 video/mp4; the errors of rollout_target (unknown run, bad seed, missing checkpoint), or
// 400 when the checkpoint is not a policy (one being written).
Response rollout_video_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                                const std::string& seed);

}  // namespace edac::dashboard
