// The paper's and CORL's published normalised scores of the learners on the D4RL tasks
// (data/published-scores.json, with its sources): what reports print beside a sweep's own
// numbers and what learning-curve figures draw as reference lines. In data/ so that both the
// dashboard and the sweep reports (above it) read them through this one reader.
#pragma once
#include <cmath>
#include <string>

namespace edac::data {

struct PublishedScore {
  double mean = NAN, std = NAN;  // NAN: not published
};

// `source` is "paper", "corl_last" or "corl_best"; `algorithm` a learner name (edac, sac-n,
// cql, bc); `task` as "halfcheetah-medium". A score not published is NAN.
PublishedScore published_score(const std::string& source, const std::string& algorithm, const std::string& task);

// The task the published tables list a run under, from its env_name: "hopper-medium-replay-v2"
// -> "hopper-medium-replay"; an env_name that is not a D4RL name is returned as it is.
std::string published_task(const std::string& env_name);

}  // namespace edac::data
