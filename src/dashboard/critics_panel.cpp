#include "dashboard/critics_panel.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "dashboard/checkpoint_critics.h"
#include "dashboard/curves.h"
#include "env/environment.h"
#include "train/dataset.h"

namespace edac::dashboard {

nlohmann::json critics_panel(const train::RunStatus& run, const std::string& checkpoint_path, std::int64_t row, int dim,
                             int points) {
  const env::EnvSpec spec = env::env_spec(run.config.env_name);
  const io::TensorFile file = io::read_safetensors(checkpoint_path);
  std::string why;
  std::optional<CheckpointCritics> critics = CheckpointCritics::load(file, run.config, spec.obs_dim, spec.act_dim, why);
  if (!critics) throw BadCriticsRequest(std::filesystem::path(checkpoint_path).filename().string() + ": " + why);
  if (dim < 0 || dim >= spec.act_dim)
    throw BadCriticsRequest("action dimension " + std::to_string(dim) + " is not one of " + spec.name + "'s 0.." +
                            std::to_string(spec.act_dim - 1));
  const train::PreparedData data = train::prepare_data(run.config, spec);
  const data::TransitionSet& t = data.transitions;
  if (row < 0 || row >= t.size)
    throw BadCriticsRequest("row " + std::to_string(row) + " is not in the dataset's 0.." + std::to_string(t.size - 1));
  const auto O = static_cast<std::size_t>(t.obs_dim), A = static_cast<std::size_t>(t.act_dim);
  const std::vector<double> obs(t.observations.begin() + static_cast<long>(row * O),
                                t.observations.begin() + static_cast<long>((row + 1) * O));
  std::vector<double> action(t.actions.begin() + static_cast<long>(row * A), t.actions.begin() + static_cast<long>((row + 1) * A));
  const double data_value = action[static_cast<std::size_t>(dim)];

  std::vector<double> grid;
  for (int k = 0; k < points; ++k) grid.push_back(-1.0 + 2.0 * k / (points - 1));
  grid.push_back(data_value);
  std::sort(grid.begin(), grid.end());
  nlohmann::json out_points = nlohmann::json::array();
  for (double a : grid) {
    action[static_cast<std::size_t>(dim)] = a;
    const std::vector<double> q = critics->q_values(obs, action);
    const MeanStd spread = mean_std(q);  // the ensemble's own spread: population std
    out_points.push_back({{"action", a},
                          {"q", q},
                          {"min", *std::min_element(q.begin(), q.end())},
                          {"mean", spread.mean},
                          {"std", spread.std}});
  }
  return {{"env", spec.name},
          {"checkpoint", std::filesystem::path(checkpoint_path).filename().string()},
          {"row", row},
          {"rows", t.size},
          {"dim", dim},
          {"act_dim", spec.act_dim},
          {"critics", critics->members()},
          {"dataset_action", data_value},
          {"points", out_points}};
}

}  // namespace edac::dashboard
