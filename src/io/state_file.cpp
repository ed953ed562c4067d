#include "io/state_file.h"

#include <bit>
#include <iomanip>
#include <sstream>

#include "core/error.h"

namespace edac::io {

std::string hex64(std::uint64_t v) {
  std::ostringstream os;
  os << std::hex << std::setw(16) << std::setfill('0') << v;
  return os.str();
}

std::uint64_t parse_hex64(const std::string& s, const std::string& what) {
  std::size_t used = 0;
  std::uint64_t v = 0;
  try {
    v = std::stoull(s, &used, 16);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) throw Error(what + ": not a hexadecimal value: '" + s + "'");
  return v;
}

std::string double_bits(double v) { return hex64(std::bit_cast<std::uint64_t>(v)); }
double bits_double(const std::string& s, const std::string& what) { return std::bit_cast<double>(parse_hex64(s, what)); }

std::string rng_text(const Rng& rng) {
  const RngState& s = rng.state();
  return hex64(s.s[0]) + ":" + hex64(s.s[1]) + ":" + hex64(s.s[2]) + ":" + hex64(s.s[3]) + ":" +
         (s.has_spare_normal ? "1" : "0") + ":" + double_bits(s.spare_normal);
}

Rng rng_from_text(const std::string& text, const std::string& what) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ':')) parts.push_back(item);
  if (parts.size() != 6) throw Error(what + ": malformed random-stream state");
  RngState s;
  for (int i = 0; i < 4; ++i) s.s[i] = parse_hex64(parts[i], what);
  s.has_spare_normal = parts[4] == "1";
  s.spare_normal = bits_double(parts[5], what);
  Rng rng;
  rng.set_state(s);
  return rng;
}

std::uint64_t tensor_checksum(const TensorFile& f) {
  Hasher h;
  for (const auto& [name, t] : f.tensors) {
    h.add(name.data(), name.size());
    h.add(t.values);
  }
  return h.value();
}

CheckedStateFile::CheckedStateFile(const std::string& path, const std::string& format, const std::string& what)
    : path_(path), what_(what) {
  try {
    file_ = read_safetensors(path);
  } catch (const Error& e) {
    throw Error("corrupt " + what + ": " + e.what());
  }
  if (meta("format") != format) throw Error(path + ": format '" + meta("format") + "', expected " + format);
  if (parse_hex64(meta("checksum"), path) != tensor_checksum(file_))
    throw Error("corrupt " + what + ": " + path + ": the tensor data does not match its checksum");
}

const std::string& CheckedStateFile::meta(const std::string& key) const {
  auto it = file_.metadata.find(key);
  if (it == file_.metadata.end()) throw Error(path_ + ": not an edac " + what_ + " (metadata '" + key + "' is missing)");
  return it->second;
}

long long CheckedStateFile::integer(const std::string& key) const {
  const std::string& text = meta(key);
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw Error(path_ + ": metadata '" + key + "' is not an integer");
  return v;
}

double CheckedStateFile::bits(const std::string& key) const { return bits_double(meta(key), path_ + ": " + key); }

Rng CheckedStateFile::rng(const std::string& key) const { return rng_from_text(meta(key), path_ + ": " + key); }

namespace {

class SaveVisitor final : public algo::StateVisitor {
 public:
  explicit SaveVisitor(TensorFile& f) : f_(f) {}
  void tensor(const std::string& name, std::span<float> values) override {
    f_.tensors["learner." + name] = {{static_cast<std::int64_t>(values.size())}, {values.begin(), values.end()}};
  }
  void counter(const std::string& name, long long& value) override { f_.metadata["learner." + name] = std::to_string(value); }
  void scalar(const std::string& name, float& value) override {
    f_.metadata["learner." + name] = double_bits(static_cast<double>(value));
  }
  void rng(const std::string& name, Rng& rng) override { f_.metadata["learner." + name] = rng_text(rng); }

 private:
  TensorFile& f_;
};

class LoadVisitor final : public algo::StateVisitor {
 public:
  LoadVisitor(const TensorFile& f, const std::string& path) : f_(f), path_(path) {}
  void tensor(const std::string& name, std::span<float> values) override {
    const Tensor& t = f_.at("learner." + name, path_);
    if (t.values.size() != values.size())
      throw Error(path_ + ": tensor 'learner." + name + "' has " + std::to_string(t.values.size()) +
                  " values, this config needs " + std::to_string(values.size()) + " (a checkpoint of another config?)");
    std::copy(t.values.begin(), t.values.end(), values.begin());
  }
  void counter(const std::string& name, long long& value) override {
    const std::string& text = meta("learner." + name);
    try {
      value = std::stoll(text);
    } catch (const std::exception&) {
      throw Error(path_ + ": metadata 'learner." + name + "' is not an integer");
    }
  }
  void scalar(const std::string& name, float& value) override {
    value = static_cast<float>(bits_double(meta("learner." + name), path_ + ": learner." + name));
  }
  void rng(const std::string& name, Rng& rng) override { rng = rng_from_text(meta("learner." + name), path_); }

 private:
  const std::string& meta(const std::string& key) {
    auto it = f_.metadata.find(key);
    if (it == f_.metadata.end()) throw Error(path_ + ": metadata '" + key + "' is missing");
    return it->second;
  }
  const TensorFile& f_;
  std::string path_;
};

}  // namespace

void save_learner_state(algo::Learner& learner, TensorFile& f) {
  SaveVisitor visitor(f);
  learner.visit_state(visitor);
}

void load_learner_state(algo::Learner& learner, const TensorFile& f, const std::string& path) {
  LoadVisitor visitor(f, path);
  learner.visit_state(visitor);
}

}  // namespace edac::io
