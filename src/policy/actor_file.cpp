#include "policy/actor_file.h"

#include <sstream>

#include "core/error.h"

namespace edac::policy {
namespace {

std::string join(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}

int parse_int(const std::map<std::string, std::string>& m, const std::string& key, const std::string& path) {
  auto it = m.find(key);
  if (it == m.end()) throw Error(path + ": metadata '" + key + "' is missing (not an edac actor file?)");
  try {
    return std::stoi(it->second);
  } catch (const std::exception&) {
    throw Error(path + ": metadata '" + key + "' is not an integer: '" + it->second + "'");
  }
}

}  // namespace

io::TensorFile actor_tensors(const nn::TanhGaussianActor<float>& actor, std::map<std::string, std::string> metadata) {
  const nn::MlpShape& s = actor.shape;
  io::TensorFile f;
  f.metadata = std::move(metadata);
  f.metadata["format"] = "edac-actor-v1";
  f.metadata["obs_dim"] = std::to_string(actor.obs_dim);
  f.metadata["act_dim"] = std::to_string(actor.act_dim);
  f.metadata["hidden"] = join(std::vector<int>(s.sizes.begin() + 1, s.sizes.end() - 1));
  f.metadata["max_action"] = std::to_string(actor.max_action);
  const float* p = actor.params.data();
  for (int l = 0; l < s.num_hidden(); ++l) {
    const int in = s.sizes[l], out = s.sizes[l + 1];
    f.tensors["actor.hidden." + std::to_string(l) + ".weight"] = {
        {in, out}, std::vector<float>(p + s.weight_offset[l], p + s.weight_offset[l] + std::size_t(in) * out)};
    f.tensors["actor.hidden." + std::to_string(l) + ".bias"] = {
        {out}, std::vector<float>(p + s.bias_offset[l], p + s.bias_offset[l] + out)};
  }
  // The output layer holds both heads side by side: columns [0, A) mean, [A, 2A) log-std.
  const int L = s.num_hidden(), h = s.sizes[L], A = actor.act_dim;
  const float* W = p + s.weight_offset[L];
  const float* b = p + s.bias_offset[L];
  for (int head = 0; head < 2; ++head) {
    io::Tensor w{{h, A}, std::vector<float>(std::size_t(h) * A)}, bias{{A}, std::vector<float>(A)};
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < A; ++j) w.values[std::size_t(i) * A + j] = W[std::size_t(i) * 2 * A + head * A + j];
    for (int j = 0; j < A; ++j) bias.values[j] = b[head * A + j];
    const std::string name = head == 0 ? "actor.mean" : "actor.log_std";
    f.tensors[name + ".weight"] = std::move(w);
    f.tensors[name + ".bias"] = std::move(bias);
  }
  return f;
}

void save_actor(const std::string& path, const nn::TanhGaussianActor<float>& actor,
                std::map<std::string, std::string> metadata) {
  io::write_safetensors(path, actor_tensors(actor, std::move(metadata)));
}

nn::TanhGaussianActor<float> actor_from_tensors(const io::TensorFile& f, const std::string& path) {
  const int obs = parse_int(f.metadata, "obs_dim", path), act = parse_int(f.metadata, "act_dim", path);
  std::vector<int> hidden;
  {
    auto it = f.metadata.find("hidden");
    if (it == f.metadata.end()) throw Error(path + ": metadata 'hidden' is missing");
    std::stringstream ss(it->second);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        hidden.push_back(std::stoi(item));
      } catch (const std::exception&) {
        throw Error(path + ": metadata 'hidden' is not a list of integers: '" + it->second + "'");
      }
    }
  }
  float max_action = 1.0f;
  if (auto it = f.metadata.find("max_action"); it != f.metadata.end()) max_action = std::stof(it->second);
  nn::TanhGaussianActor<float> actor(obs, act, hidden, max_action);
  const nn::MlpShape& s = actor.shape;
  float* p = actor.params.data();
  auto take = [&](const std::string& name, std::vector<std::int64_t> shape) -> const std::vector<float>& {
    const io::Tensor& t = f.at(name, path);
    if (t.shape != shape) {
      std::string want, got;
      for (auto d : shape) want += (want.empty() ? "" : ", ") + std::to_string(d);
      for (auto d : t.shape) got += (got.empty() ? "" : ", ") + std::to_string(d);
      throw Error(path + ": tensor '" + name + "' has shape (" + got + "), expected (" + want + ")");
    }
    return t.values;
  };
  for (int l = 0; l < s.num_hidden(); ++l) {
    const int in = s.sizes[l], out = s.sizes[l + 1];
    const auto& w = take("actor.hidden." + std::to_string(l) + ".weight", {in, out});
    std::copy(w.begin(), w.end(), p + s.weight_offset[l]);
    const auto& b = take("actor.hidden." + std::to_string(l) + ".bias", {out});
    std::copy(b.begin(), b.end(), p + s.bias_offset[l]);
  }
  const int L = s.num_hidden(), h = s.sizes[L];
  for (int head = 0; head < 2; ++head) {
    const std::string name = head == 0 ? "actor.mean" : "actor.log_std";
    const auto& w = take(name + ".weight", {h, act});
    const auto& b = take(name + ".bias", {act});
    for (int i = 0; i < h; ++i)
      for (int j = 0; j < act; ++j) p[s.weight_offset[L] + std::size_t(i) * 2 * act + head * act + j] = w[std::size_t(i) * act + j];
    for (int j = 0; j < act; ++j) p[s.bias_offset[L] + head * act + j] = b[j];
  }
  return actor;
}

nn::TanhGaussianActor<float> load_actor(const std::string& path, std::map<std::string, std::string>* metadata) {
  const io::TensorFile f = io::read_safetensors(path);
  if (metadata) *metadata = f.metadata;
  return actor_from_tensors(f, path);
}

}  // namespace edac::policy
