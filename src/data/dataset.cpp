#include "data/dataset.h"

#include "data/minari.h"

namespace edac::data {

D4rlDataset read_dataset(const std::string& path) { return is_minari(path) ? read_minari(path) : read_d4rl(path); }

bool from_minari(const D4rlDataset& dataset) {
  const auto format = dataset.metadata.find("format");
  return format != dataset.metadata.end() && format->second == "minari";
}

TransitionSet training_transitions(const D4rlDataset& dataset, int max_episode_steps) {
  return from_minari(dataset) ? minari_transitions(dataset) : qlearning_dataset(dataset, false, max_episode_steps);
}

}  // namespace edac::data
