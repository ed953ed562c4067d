#include "collect/d4rl_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"
#include "io/safetensors.h"
#include "policy/actor_file.h"

namespace edac::collect {
namespace {

// rows × cols row-major to cols × rows: edac's [in, out] weights and PyTorch's (out, in).
template <class From, class To>
std::vector<To> transposed(const std::vector<From>& values, std::size_t rows, std::size_t cols) {
  std::vector<To> out(values.size());
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) out[c * rows + r] = static_cast<To>(values[r * cols + c]);
  return out;
}

std::string shape_text(const std::vector<std::uint64_t>& shape) {
  return io::shape_text(std::vector<std::int64_t>(shape.begin(), shape.end()));
}

// (rlkit's layer name, edac's tensor name) for the heads.
const std::pair<const char*, const char*> kHeads[] = {{"last_fc", "actor.mean"}, {"last_fc_log_std", "actor.log_std"}};

}  // namespace

void add_policy_metadata(data::D4rlDataset& out, const nn::TanhGaussianActor<float>& actor,
                         const std::map<std::string, std::string>& actor_metadata) {
  using Type = data::MetadataArray::Type;
  const io::TensorFile tensors = policy::actor_tensors(actor);
  auto put = [&](const std::string& key, const io::Tensor& t) {
    data::MetadataArray m;
    if (t.shape.size() == 1) {
      m.shape = {static_cast<std::uint64_t>(t.shape[0])};
      m.values.assign(t.values.begin(), t.values.end());
    } else {
      const auto in = static_cast<std::size_t>(t.shape[0]), out_dim = static_cast<std::size_t>(t.shape[1]);
      m.shape = {out_dim, in};
      m.values = transposed<float, double>(t.values, in, out_dim);
    }
    out.metadata_arrays["policy/" + key] = std::move(m);
  };
  const int layers = static_cast<int>(actor.shape.sizes.size()) - 2;
  for (int l = 0; l < layers; ++l) {
    const std::string edac_name = "actor.hidden." + std::to_string(l), rlkit_name = "fc" + std::to_string(l);
    put(rlkit_name + "/weight", tensors.tensors.at(edac_name + ".weight"));
    put(rlkit_name + "/bias", tensors.tensors.at(edac_name + ".bias"));
  }
  for (const auto& [rlkit_name, edac_name] : kHeads) {
    put(std::string(rlkit_name) + "/weight", tensors.tensors.at(std::string(edac_name) + ".weight"));
    put(std::string(rlkit_name) + "/bias", tensors.tensors.at(std::string(edac_name) + ".bias"));
  }
  out.metadata["policy/nonlinearity"] = "relu";
  out.metadata["policy/output_distribution"] = "tanh_gaussian";
  out.metadata_arrays["policy/log_std_min"] = {Type::float32, {}, {nn::kLogStdMin}};
  out.metadata_arrays["policy/log_std_max"] = {Type::float32, {}, {nn::kLogStdMax}};
  if (actor.max_action != 1.0f)  // rlkit's policies act in [−1, 1]
    out.metadata_arrays["policy/max_action"] = {Type::float32, {}, {actor.max_action}};
  // (A policy trained elsewhere may have no steps: then no iteration, as it is unknown.)
  const auto steps = actor_metadata.find("steps");
  double n = 0;
  if (steps != actor_metadata.end() && read_finite_number(steps->second, n) && n >= 0 && n == std::floor(n) &&
      n < 1e12)
    out.metadata_arrays["iteration"] = {Type::int32, {}, {std::floor(n / 1000)}};
}

DatasetPolicy policy_of_dataset(const data::D4rlDataset& ds) {
  const auto& arrays = ds.metadata_arrays;
  auto fail = [&](const std::string& what) -> void { throw Error(ds.path + ": " + what); };
  if (std::none_of(arrays.begin(), arrays.end(), [](const auto& a) { return a.first.rfind("policy/", 0) == 0; }))
    fail("has no behaviour policy (no metadata/policy/ arrays); D4RL's medium and expert files hold one, its random, "
         "medium-expert and replay files none");
  for (const auto& [key, want] : {std::pair{"nonlinearity", "relu"}, {"output_distribution", "tanh_gaussian"}}) {
    const auto it = ds.metadata.find(std::string("policy/") + key);
    if (it != ds.metadata.end() && it->second != want)
      fail(std::string("metadata/policy/") + key + " is '" + printable(it->second) + "'; edac's actors are " + want);
  }
  // `why`: what sets the expected shape, for the message.
  auto array = [&](const std::string& key, const std::vector<std::uint64_t>& shape,
                   const std::string& why) -> const data::MetadataArray& {
    const auto it = arrays.find("policy/" + key);
    if (it == arrays.end()) fail("metadata/policy/" + key + " is missing");
    if (it->second.shape != shape)
      fail("metadata/policy/" + key + " has shape " + shape_text(it->second.shape) + "; " + why + " need " +
           shape_text(shape));
    std::uint64_t count = 1;
    for (std::uint64_t d : shape) count *= d;
    if (it->second.values.size() != count)
      fail("metadata/policy/" + key + " holds " + std::to_string(it->second.values.size()) + " values, not its shape's " +
           std::to_string(count));
    const auto& values = it->second.values;
    const auto bad = std::find_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); });
    if (bad != values.end())
      fail("metadata/policy/" + key + " has a non-finite value at index " + std::to_string(bad - values.begin()));
    return it->second;
  };
  auto scalar = [&](const std::string& key, double fallback) {
    const auto it = ds.metadata.find("policy/" + key);
    double v = fallback;
    if (it != ds.metadata.end() && !read_finite_number(it->second, v))
      fail("metadata/policy/" + key + " is '" + printable(it->second) + "', not a number");
    return v;
  };

  io::TensorFile f;
  std::vector<int> hidden;
  std::uint64_t in = static_cast<std::uint64_t>(ds.obs_dim);
  std::string in_is = "the file's observations (" + std::to_string(ds.obs_dim) + ")";
  int layers = 0;
  while (arrays.count("policy/fc" + std::to_string(layers) + "/weight")) ++layers;
  for (const auto& entry : arrays) {  // a layer after a gap would be dropped without a word
    int l = -1;
    char slash = 0;
    if (std::sscanf(entry.first.c_str(), "policy/fc%d%c", &l, &slash) == 2 && slash == '/' && l >= layers)
      fail("metadata/" + entry.first + " follows no metadata/policy/fc" + std::to_string(l - 1) +
           "/weight: the hidden layers must be fc0, fc1, … without a gap");
  }
  for (int l = 0; l < layers; ++l) {
    const std::string rlkit_name = "fc" + std::to_string(l), edac_name = "actor.hidden." + std::to_string(l);
    const auto& given = arrays.at("policy/" + rlkit_name + "/weight");
    const std::uint64_t width = given.shape.size() == 2 ? given.shape[0] : 0;
    if (given.shape.size() == 2 && (width < 1 || width > (1u << 24)))
      fail("metadata/policy/" + rlkit_name + "/weight has " + std::to_string(width) +
           " rows: a layer's width is 1 to 16777216");
    const auto& w = array(rlkit_name + "/weight", {width, in},
                          "its " + std::to_string(width) + " rows and " + in_is + " as inputs");
    const auto& b = array(rlkit_name + "/bias", {width}, "its weight's " + std::to_string(width) + " rows");
    f.tensors[edac_name + ".weight"] = {{static_cast<std::int64_t>(in), static_cast<std::int64_t>(width)},
                                        transposed<double, float>(w.values, width, in)};
    f.tensors[edac_name + ".bias"] = {{static_cast<std::int64_t>(width)}, {b.values.begin(), b.values.end()}};
    hidden.push_back(static_cast<int>(width));
    in = width;
    in_is = "metadata/policy/" + rlkit_name + "'s " + std::to_string(width) + " outputs";
  }
  if (hidden.empty()) fail("metadata/policy/fc0/weight is missing");
  const auto act = static_cast<std::uint64_t>(ds.act_dim);
  const std::string head_why = in_is + " and the file's actions (" + std::to_string(ds.act_dim) + ")";
  for (const auto& [rlkit_name, edac_name] : kHeads) {
    const auto& w = array(std::string(rlkit_name) + "/weight", {act, in}, head_why);
    const auto& b = array(std::string(rlkit_name) + "/bias", {act}, "the file's actions");
    f.tensors[std::string(edac_name) + ".weight"] = {{static_cast<std::int64_t>(in), static_cast<std::int64_t>(act)},
                                                     transposed<double, float>(w.values, act, in)};
    f.tensors[std::string(edac_name) + ".bias"] = {{static_cast<std::int64_t>(act)}, {b.values.begin(), b.values.end()}};
  }
  f.metadata["format"] = "edac-actor-v1";
  f.metadata["obs_dim"] = std::to_string(ds.obs_dim);
  f.metadata["act_dim"] = std::to_string(ds.act_dim);
  std::vector<std::string> widths;
  for (int h : hidden) widths.push_back(std::to_string(h));
  f.metadata["hidden"] = join(widths, ",");
  f.metadata["max_action"] = format_number(scalar("max_action", 1.0));

  DatasetPolicy p;
  p.actor = policy::actor_from_tensors(f, ds.path + " (metadata/policy/)");
  p.log_std_min = scalar("log_std_min", -20.0);  // rlkit's, unless the file names its own
  p.log_std_max = scalar("log_std_max", 2.0);
  if (!(p.log_std_min <= p.log_std_max))
    fail("metadata/policy/log_std_min (" + format_number(p.log_std_min) + ") is above log_std_max (" +
         format_number(p.log_std_max) + ")");
  if (!ds.env.empty()) p.metadata["env"] = ds.env;
  if (!ds.kind.empty()) p.metadata["kind"] = ds.kind;
  p.metadata["source"] = ds.path;
  if (ds.metadata.count("iteration")) p.metadata["d4rl_iteration"] = ds.metadata.at("iteration");
  p.metadata["source_log_std_bounds"] = format_number(p.log_std_min) + "," + format_number(p.log_std_max);

  // Where edac's bounds change the policy: the raw log σ clamped to the file's bounds and to
  // edac's differ, at the file's own states.
  p.checked_rows = std::min<std::int64_t>(ds.rows, 2000);
  if (ds.observations.size() < static_cast<std::size_t>(p.checked_rows) * static_cast<std::size_t>(ds.obs_dim))
    fail("observations holds " + std::to_string(ds.observations.size()) + " values, fewer than its rows say");
  if (p.checked_rows > 0) {
    const int B = static_cast<int>(p.checked_rows), A = ds.act_dim;
    nn::ActorWorkspace<float> ws(p.actor, B);
    std::vector<float> actions(static_cast<std::size_t>(B) * A);
    nn::actor_deterministic(p.actor, B, ds.observations.data(), ws, actions.data());
    for (int r = 0; r < B; ++r) {
      bool outside = false;
      for (int k = 0; k < A; ++k) {
        const double raw = ws.head[static_cast<std::size_t>(r) * 2 * A + A + k];
        outside = outside ||
                  std::clamp(raw, p.log_std_min, p.log_std_max) != std::clamp(raw, nn::kLogStdMin, nn::kLogStdMax);
      }
      p.rows_outside_bounds += outside;
    }
  }
  return p;
}

}  // namespace edac::collect
