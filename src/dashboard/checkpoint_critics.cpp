#include "dashboard/checkpoint_critics.h"

namespace edac::dashboard {

std::optional<CheckpointCritics> CheckpointCritics::load(const io::TensorFile& file, const train::TrainConfig& c,
                                                         int obs_dim, int act_dim, std::string& why) {
  const auto it = file.tensors.find("learner.critics");
  if (it == file.tensors.end()) {
    why = "this learner keeps no critics";
    return std::nullopt;
  }
  const std::size_t size = it->second.values.size();
  for (int layers : {c.num_hidden_layers, c.q_n_hidden_layers}) {
    std::vector<int> sizes{obs_dim + act_dim};
    for (int l = 0; l < layers; ++l) sizes.push_back(c.hidden_dim);
    sizes.push_back(1);
    nn::MlpShape shape(sizes);
    if (shape.num_params == 0 || size % shape.num_params != 0) continue;
    CheckpointCritics critics;
    critics.members_ = static_cast<int>(size / shape.num_params);
    critics.params_ = it->second.values;
    critics.shape_ = std::move(shape);
    return critics;
  }
  why = "the checkpoint's critics do not match its config's width";
  return std::nullopt;
}

std::vector<double> CheckpointCritics::q_values(std::span<const double> obs, std::span<const double> action) {
  if (buffers_.rows() == 0) buffers_ = nn::LayerBuffers<float>(shape_, 1);  // made here: it points into itself
  std::vector<float> x(obs.begin(), obs.end());
  x.insert(x.end(), action.begin(), action.end());
  std::vector<double> q;
  for (int i = 0; i < members_; ++i) {
    float out = 0;
    nn::mlp_forward(shape_, params_.data() + static_cast<std::size_t>(i) * shape_.num_params, 1, x.data(),
                    static_cast<int>(x.size()), buffers_.layers(), &out);
    q.push_back(out);
  }
  return q;
}

}  // namespace edac::dashboard
