#include "dashboard/rollout_view.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <vector>

#include "dashboard/checkpoint_critics.h"
#include "dashboard/pose.h"
#include "env/rollout.h"
#include "eval/actor_policy.h"
#include "io/safetensors.h"
#include "policy/actor_file.h"
#include "io/json_number.h"

namespace edac::dashboard {

namespace {

double round4(double v) { return std::round(v * 1e4) / 1e4; }

}  // namespace

nlohmann::json rollout_view(const train::RunStatus& run, const std::string& checkpoint_path, std::uint64_t seed) {
  const io::TensorFile file = io::read_safetensors(checkpoint_path);
  eval::ActorPolicy policy(policy::actor_from_tensors(file, checkpoint_path), /*stochastic=*/false);
  const auto env = env::make_env(run.config.env_name);
  const env::EnvSpec& spec = env->spec();
  std::string q_note;
  std::optional<CheckpointCritics> critics;
  if (run.config.normalize)
    q_note = "the critics see normalised observations, whose statistics come from the dataset";
  else
    critics = CheckpointCritics::load(file, run.config, spec.obs_dim, spec.act_dim, q_note);

  nlohmann::json frames = nlohmann::json::array(), steps = nlohmann::json::array();
  // Frame t is the state step t starts from, the one its action and Q(s, a) are of: posed on a
  // second copy of the env, since the hook runs after the step.
  const auto viewer = env::make_env(run.config.env_name);
  // Episode 0 of the seed, as edac eval and edac render play it: the same episode in all three.
  const env::EpisodeResult result = env::rollout(*env, policy, env::episode_seed(seed, 0), [&](const env::StepRecord& r) {
    viewer->set_state(*r.before);
    const nlohmann::json view = side_view(*viewer);
    nlohmann::json geoms = nlohmann::json::array(), joints = nlohmann::json::array();
    for (const auto& g : view["geoms"])
      for (const char* end : {"from", "to"})
        for (const auto& v : g[end]) geoms.push_back(round4(v.get<double>()));
    for (const auto& j : view["joints"])
      for (const auto& v : j["anchor"]) joints.push_back(round4(v.get<double>()));
    frames.push_back({{"geoms", geoms}, {"joints", joints}});
    double q_min = NAN, q_mean = NAN, q_max = NAN;
    if (critics) {
      const std::vector<double> q = critics->q_values(r.observation, r.action);
      q_min = *std::min_element(q.begin(), q.end());
      q_max = *std::max_element(q.begin(), q.end());
      q_mean = 0;
      for (double v : q) q_mean += v / static_cast<double>(q.size());
    }
    steps.push_back({{"t", r.t}, {"reward", r.result->reward}, {"q_min", io::json_number(q_min)},
                     {"q_mean", io::json_number(q_mean)}, {"q_max", io::json_number(q_max)}});
    return true;
  });

  // The names and radii once; the frames carry only positions.
  const nlohmann::json still = side_view(*env);
  nlohmann::json geoms = nlohmann::json::array(), joint_names = nlohmann::json::array();
  for (const auto& g : still["geoms"]) geoms.push_back({{"name", g["name"]}, {"body", g["body"]}, {"radius", g["radius"]}});
  for (const auto& j : still["joints"]) joint_names.push_back(j["name"]);
  return {{"env", spec.name},
          {"checkpoint", std::filesystem::path(checkpoint_path).filename().string()},
          {"seed", seed},
          {"dt", spec.dt},
          {"return", result.episode_return},
          {"length", result.length},
          {"normalized_score", result.normalized_score},
          {"critics", critics ? critics->members() : 0},
          {"geoms", geoms},
          {"joint_names", joint_names},
          {"frames", frames},
          {"steps", steps},
          {"q_note", q_note}};
}

}  // namespace edac::dashboard
