#include "data/published_scores.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/data_file.h"
#include "core/error.h"
#include "data/d4rl.h"

namespace edac::data {
namespace {

const nlohmann::json& published() {
  static const nlohmann::json j = [] {
    const std::string path = data_file("data/published-scores.json");
    std::ifstream in(path, std::ios::binary);
    nlohmann::json parsed = nlohmann::json::parse(in, nullptr, false);
    if (!parsed.is_object() || !parsed.contains("scores") || !parsed["scores"].is_object())
      throw Error(path + ": not the published scores file edac ships (no \"scores\" object)");
    return parsed;
  }();
  return j;
}

}  // namespace

PublishedScore published_score(const std::string& source, const std::string& algorithm, const std::string& task) {
  PublishedScore out;
  const nlohmann::json& scores = published()["scores"];
  const auto s = scores.find(source);
  if (s == scores.end() || !s->is_object()) return out;
  const auto a = s->find(algorithm);
  if (a == s->end() || !a->is_object()) return out;
  const auto t = a->find(task);
  if (t == a->end() || !t->is_object()) return out;
  if (const auto m = t->find("mean"); m != t->end() && m->is_number()) out.mean = m->get<double>();
  if (const auto d = t->find("std"); d != t->end() && d->is_number()) out.std = d->get<double>();
  return out;
}

std::string published_task(const std::string& env_name) {
  const DatasetName n = parse_dataset_name(env_name);
  if (n.env.empty()) return env_name;
  return n.kind.empty() ? n.env : n.env + "-" + n.kind;
}

}  // namespace edac::data
