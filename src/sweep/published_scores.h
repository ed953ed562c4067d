// The paper's and CORL's published normalised scores (data/published-scores.json, with its
// sources), for reports to print beside a sweep's own numbers.
#pragma once
#include <cmath>
#include <string>

namespace edac::sweep {

struct PublishedScore {
  double mean = NAN, std = NAN;  // NAN: not published
};

// `source` is "paper", "corl_last" or "corl_best"; `algorithm` a learner name (edac, sac-n,
// cql, bc); `task` as "halfcheetah-medium". A score not published is NAN.
PublishedScore published_score(const std::string& source, const std::string& algorithm, const std::string& task);

}  // namespace edac::sweep
