// The second panel of the minimum-of-N-critics figure, from a real run: every critic of a
// checkpoint along one action dimension at a dataset state (the other action dimensions at the
// dataset's action), with their minimum, mean and standard deviation.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"
#include "train/run_status.h"

namespace edac::dashboard {

class BadCriticsRequest : public Error {
 public:
  using Error::Error;
};

// {"env", "checkpoint", "row", "rows", "dim", "act_dim", "critics", "dataset_action": value on dim,
//  "points": [{"action", "q": [per critic], "min", "mean", "std"}]   (`points` actions over [−1, 1],
//  and the dataset's own action among them)}
// The state is transition `row` of the run's dataset as training saw it (train::prepare_data:
// normalised when the config says so). Throws BadCriticsRequest for a row or dimension out of
// range or a checkpoint without critics; edac::Error when the dataset cannot be found or read.
nlohmann::json critics_panel(const train::RunStatus& run, const std::string& checkpoint_path, std::int64_t row, int dim,
                             int points);

}  // namespace edac::dashboard
