#include "policy/actor_file.h"

#include <charconv>
#include <cmath>
#include <optional>
#include <set>

#include "core/error.h"

namespace edac::policy {
namespace {

std::string join(const std::vector<int>& v) {
  std::string s;
  for (int x : v) {
    if (!s.empty()) s += ',';
    s += std::to_string(x);
  }
  return s;
}

// A layer width or dimension from the metadata: decimal digits only, the whole string, 1 to
// this bound (which keeps every product of two of them, and 2·act_dim, well inside int64 and int).
constexpr int kMaxDimension = 1 << 24;

// The whole of `text` as a positive integer of at most kMaxDimension, or nothing.
std::optional<int> parse_dimension_text(const std::string& text) {
  if (text.empty() || text.size() > 9) return std::nullopt;
  int value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  if (value < 1 || value > kMaxDimension) return std::nullopt;
  return value;
}

const std::string& metadata_value(const std::map<std::string, std::string>& m, const std::string& key,
                                  const std::string& path) {
  auto it = m.find(key);
  if (it == m.end()) throw Error(path + ": metadata '" + key + "' is missing (not an edac actor file?)");
  return it->second;
}

int parse_dimension(const std::map<std::string, std::string>& m, const std::string& key, const std::string& path) {
  const std::string& text = metadata_value(m, key, path);
  const std::optional<int> value = parse_dimension_text(text);
  if (!value)
    throw Error(path + ": metadata '" + key + "' is not a positive integer (1 to " + std::to_string(kMaxDimension) +
                "): '" + text + "'");
  return *value;
}

// "256,256": the hidden widths, comma-separated, each a positive integer, nothing else.
std::vector<int> parse_hidden(const std::map<std::string, std::string>& m, const std::string& path) {
  const std::string& text = metadata_value(m, "hidden", path);
  std::vector<int> hidden;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::optional<int> width =
        parse_dimension_text(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (!width)
      throw Error(path + ": metadata 'hidden' is not a comma-separated list of positive integers (1 to " +
                  std::to_string(kMaxDimension) + "): '" + text + "'");
    hidden.push_back(*width);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return hidden;
}

// max_action: the whole string a finite positive number; absent, 1 (files before it was written).
float parse_max_action(const std::map<std::string, std::string>& m, const std::string& path) {
  auto it = m.find("max_action");
  if (it == m.end()) return 1.0f;
  const std::string& text = it->second;
  float value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value) || !(value > 0))
    throw Error(path + ": metadata 'max_action' is not a finite positive number: '" + text + "'");
  return value;
}

using io::shape_text;

}  // namespace

io::TensorFile actor_tensors(const nn::TanhGaussianActor<float>& actor, std::map<std::string, std::string> metadata) {
  const nn::MlpShape& s = actor.shape;
  io::TensorFile f;
  f.metadata = std::move(metadata);
  f.metadata["format"] = "edac-actor-v1";
  f.metadata["obs_dim"] = std::to_string(actor.obs_dim);
  f.metadata["act_dim"] = std::to_string(actor.act_dim);
  f.metadata["hidden"] = join(std::vector<int>(s.sizes.begin() + 1, s.sizes.end() - 1));
  // The shortest text that reads back to the same float (std::to_string's six decimals would
  // turn 1e-7 into "0.000000", a file that cannot be read back).
  char max_action[32];
  const auto written = std::to_chars(max_action, max_action + sizeof max_action, actor.max_action);
  f.metadata["max_action"] = std::string(max_action, written.ptr);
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
  const int obs = parse_dimension(f.metadata, "obs_dim", path), act = parse_dimension(f.metadata, "act_dim", path);
  const std::vector<int> hidden = parse_hidden(f.metadata, path);
  const float max_action = parse_max_action(f.metadata, path);

  // The tensors the metadata's network needs, with their exact shapes. All are checked (and
  // every other actor.* tensor refused) before the actor is allocated: the network that runs
  // is then the one the file holds, and its size is bounded by the file's.
  struct Needed {
    std::string name;
    std::vector<std::int64_t> shape;
  };
  std::vector<Needed> needed;
  std::vector<int> sizes{obs};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  for (std::size_t l = 0; l < hidden.size(); ++l) {
    const std::string layer = "actor.hidden." + std::to_string(l);
    needed.push_back({layer + ".weight", {sizes[l], sizes[l + 1]}});
    needed.push_back({layer + ".bias", {sizes[l + 1]}});
  }
  for (const char* head : {"actor.mean", "actor.log_std"}) {
    needed.push_back({std::string(head) + ".weight", {hidden.back(), act}});
    needed.push_back({std::string(head) + ".bias", {act}});
  }
  std::set<std::string> needed_names;
  for (const Needed& n : needed) needed_names.insert(n.name);
  // Tensors outside actor.* are someone else's (a checkpoint's learner.* state).
  for (const auto& [name, tensor] : f.tensors)
    if (name.rfind("actor.", 0) == 0 && !needed_names.count(name))
      throw Error(path + ": tensor '" + name + "' is not part of the actor its metadata describes (obs_dim " +
                  std::to_string(obs) + ", hidden '" + f.metadata.at("hidden") + "', act_dim " + std::to_string(act) +
                  ")");
  for (const Needed& n : needed) {
    const io::Tensor& t = f.at(n.name, path);
    if (t.shape != n.shape)
      throw Error(path + ": tensor '" + n.name + "' has shape " + shape_text(t.shape) + ", expected " +
                  shape_text(n.shape));
    for (std::size_t i = 0; i < t.values.size(); ++i)
      if (!std::isfinite(t.values[i]))
        throw Error(path + ": tensor '" + n.name + "' has a non-finite value at index " + std::to_string(i));
  }

  nn::TanhGaussianActor<float> actor(obs, act, hidden, max_action);
  const nn::MlpShape& s = actor.shape;
  float* p = actor.params.data();
  for (int l = 0; l < s.num_hidden(); ++l) {
    const std::string layer = "actor.hidden." + std::to_string(l);
    const auto& w = f.at(layer + ".weight", path).values;
    std::copy(w.begin(), w.end(), p + s.weight_offset[l]);
    const auto& b = f.at(layer + ".bias", path).values;
    std::copy(b.begin(), b.end(), p + s.bias_offset[l]);
  }
  // The output layer holds both heads side by side: columns [0, A) mean, [A, 2A) log-std.
  const int L = s.num_hidden(), h = s.sizes[L];
  for (int head = 0; head < 2; ++head) {
    const std::string name = head == 0 ? "actor.mean" : "actor.log_std";
    const auto& w = f.at(name + ".weight", path).values;
    const auto& b = f.at(name + ".bias", path).values;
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
