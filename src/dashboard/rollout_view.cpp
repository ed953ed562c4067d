#include "dashboard/rollout_view.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <vector>

#include "dashboard/pose.h"
#include "env/rollout.h"
#include "eval/actor_policy.h"
#include "io/safetensors.h"
#include "nn/mlp.h"
#include "policy/actor_file.h"

namespace edac::dashboard {

namespace {

// The critics of a checkpoint, as one MLP shape and N members' parameters, evaluated on
// concat(observation, action). Training keeps them as one block, "learner.critics"; its size
// says how many members of the run's width there are (SAC-N and EDAC: num_critics with
// num_hidden_layers; CQL: two with q_n_hidden_layers), so nothing here names a learner.
struct Critics {
  nn::MlpShape shape;
  int members = 0;
  std::vector<float> params;
  nn::LayerBuffers<float> buffers;

  std::vector<double> q_values(std::span<const double> obs, std::span<const double> action) {
    if (buffers.rows() == 0) buffers = nn::LayerBuffers<float>(shape, 1);  // made here: it points into itself
    std::vector<float> x(obs.begin(), obs.end());
    x.insert(x.end(), action.begin(), action.end());
    std::vector<double> q;
    for (int i = 0; i < members; ++i) {
      float out = 0;
      nn::mlp_forward(shape, params.data() + static_cast<std::size_t>(i) * shape.num_params, 1, x.data(),
                      static_cast<int>(x.size()), buffers.layers(), &out);
      q.push_back(out);
    }
    return q;
  }
};

std::optional<Critics> load_critics(const io::TensorFile& file, const train::TrainConfig& c, int obs_dim, int act_dim,
                                    std::string& note) {
  const auto it = file.tensors.find("learner.critics");
  if (it == file.tensors.end()) {
    note = "this learner keeps no critics";
    return std::nullopt;
  }
  if (c.normalize) {
    note = "the critics see normalised observations, whose statistics come from the dataset";
    return std::nullopt;
  }
  const std::size_t size = it->second.values.size();
  for (int layers : {c.num_hidden_layers, c.q_n_hidden_layers}) {
    std::vector<int> sizes{obs_dim + act_dim};
    for (int l = 0; l < layers; ++l) sizes.push_back(c.hidden_dim);
    sizes.push_back(1);
    nn::MlpShape shape(sizes);
    if (shape.num_params == 0 || size % shape.num_params != 0) continue;
    Critics critics;
    critics.members = static_cast<int>(size / shape.num_params);
    critics.params = it->second.values;
    critics.shape = std::move(shape);
    return critics;
  }
  note = "the checkpoint's critics do not match its config's width";
  return std::nullopt;
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

nlohmann::json rollout_view(const train::RunStatus& run, const std::string& checkpoint_path, std::uint64_t seed) {
  const io::TensorFile file = io::read_safetensors(checkpoint_path);
  eval::ActorPolicy policy(policy::actor_from_tensors(file, checkpoint_path), /*stochastic=*/false);
  const auto env = env::make_env(run.config.env_name);
  const env::EnvSpec& spec = env->spec();
  std::string q_note;
  std::optional<Critics> critics = load_critics(file, run.config, spec.obs_dim, spec.act_dim, q_note);

  nlohmann::json frames = nlohmann::json::array(), steps = nlohmann::json::array();
  // Episode 0 of the seed, as edac eval and edac render play it: the same episode in all three.
  const env::EpisodeResult result = env::rollout(*env, policy, env::episode_seed(seed, 0), [&](const env::StepRecord& r) {
    const nlohmann::json view = side_view(*env);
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
    steps.push_back({{"t", r.t}, {"reward", r.result->reward}, {"q_min", number_or_null(q_min)},
                     {"q_mean", number_or_null(q_mean)}, {"q_max", number_or_null(q_max)}});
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
          {"critics", critics ? critics->members : 0},
          {"geoms", geoms},
          {"joint_names", joint_names},
          {"frames", frames},
          {"steps", steps},
          {"q_note", q_note}};
}

}  // namespace edac::dashboard
