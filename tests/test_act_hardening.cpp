// Actor files are loaded strictly (the network that runs is the one the file holds) and the
// `edac act` loop answers every input line, whatever bytes it holds, with exactly one line.
#include <edac/policy.h>
#include <gtest/gtest.h>

#include "expect_text.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "core/rng.h"
#include "io/safetensors.h"
#include "nn/actor.h"
#include "policy/act_server.h"
#include "policy/actor_file.h"

namespace edac {
namespace {

namespace fs = std::filesystem;


std::string scratch_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("edac_test_act_hardening_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

nn::TanhGaussianActor<float> random_actor(int obs, int act, const std::vector<int>& hidden) {
  nn::TanhGaussianActor<float> actor(obs, act, hidden);
  Rng rng(5, "init");
  nn::init_actor_official(actor, rng);
  for (auto& p : actor.params) p += float(rng.uniform(-0.2, 0.2));
  return actor;
}

// The tensors of an 11 → 32 → 32 → 3 actor, for editing into broken files.
io::TensorFile two_layer_file() { return policy::actor_tensors(random_actor(11, 3, {32, 32})); }

// The message loading `file` throws, or "" when it loads.
std::string load_error(const io::TensorFile& file) {
  const std::string path = scratch_path("actor.safetensors");
  io::write_safetensors(path, file);
  try {
    policy::load_actor(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ActorLoading, HiddenSizesMustDescribeEveryLayerTheFileHolds) {
  io::TensorFile f = two_layer_file();
  EXPECT_EQ(load_error(f), "");
  f.metadata["hidden"] = "32";  // the file has two hidden layers: the second would be ignored
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.hidden.1.bias' is not part of the actor its metadata describes");
  for (const char* hidden : {"32;32", "32,32,", ",32,32", "32,,32", "", " 32,32", "32,32 ", "32,+32", "32,-32",
                             "32,0", "32,3.5", "32,99999999999999999999", "32,0x20"}) {
    f.metadata["hidden"] = hidden;
    EXPECT_CONTAINS(load_error(f), "metadata 'hidden' is not a comma-separated list of positive integers");
  }
}

TEST(ActorLoading, DimensionsAreWholePositiveIntegers) {
  for (const char* key : {"obs_dim", "act_dim"}) {
    for (const char* value : {"17x", "11 ", " 11", "+11", "-11", "0", "", "1e1", "11.0", "4294967307"}) {
      io::TensorFile f = two_layer_file();
      f.metadata[key] = value;
      EXPECT_CONTAINS(load_error(f), std::string("metadata '") + key + "' is not a positive integer");
    }
  }
  io::TensorFile f = two_layer_file();
  f.metadata.erase("obs_dim");
  EXPECT_CONTAINS(load_error(f), "metadata 'obs_dim' is missing");
}

TEST(ActorLoading, MaxActionIsAFinitePositiveNumberAndTheErrorNamesIt) {
  for (const char* value : {"abc", "", "1.0x", " 1", "0", "-1", "nan", "inf", "1e39"}) {
    io::TensorFile f = two_layer_file();
    f.metadata["max_action"] = value;
    const std::string m = load_error(f);
    EXPECT_CONTAINS(m, "metadata 'max_action' is not a finite positive number");
    EXPECT_EQ(m.find("stof"), std::string::npos) << m;
  }
  io::TensorFile f = two_layer_file();
  f.metadata["max_action"] = "2.5";
  const std::string path = scratch_path("max_action.safetensors");
  io::write_safetensors(path, f);
  EXPECT_EQ(policy::load_actor(path).max_action, 2.5f);
}

TEST(ActorLoading, EveryActorTensorIsUsedAndExactlyShaped) {
  io::TensorFile f = two_layer_file();
  f.tensors["actor.foo"] = {{1}, {0.f}};
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.foo' is not part of the actor");
  f = two_layer_file();
  f.tensors["actor.hidden.2.weight"] = {{32, 32}, std::vector<float>(32 * 32)};
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.hidden.2.weight' is not part of the actor");
  // A checkpoint's other state lies beside the actor.
  f = two_layer_file();
  f.tensors["learner.critic.params"] = {{3}, {1.f, 2.f, 3.f}};
  EXPECT_EQ(load_error(f), "");
  // A weight flattened to one dimension has the right number of values but not the shape.
  f = two_layer_file();
  f.tensors["actor.hidden.0.weight"].shape = {11 * 32};
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.hidden.0.weight' has shape (352), expected (11, 32)");
  f = two_layer_file();
  f.tensors["actor.mean.bias"].shape = {1, 3};
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.mean.bias' has shape (1, 3), expected (3)");
  f = two_layer_file();
  f.tensors["actor.hidden.0.weight"].shape = {32, 11};
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.hidden.0.weight' has shape (32, 11), expected (11, 32)");
  f = two_layer_file();
  f.tensors.erase("actor.log_std.weight");
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.log_std.weight' is missing");
}

TEST(ActorLoading, ANonFiniteWeightRefusesTheFile) {
  io::TensorFile f = two_layer_file();
  f.tensors["actor.hidden.0.weight"].values[7] = std::numeric_limits<float>::quiet_NaN();
  const std::string path = scratch_path("nan_actor.safetensors");
  io::write_safetensors(path, f);
  try {
    Policy::load(path);
    FAIL() << "a NaN weight loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": tensor 'actor.hidden.0.weight' has a non-finite value at index 7");
  }
  f = two_layer_file();
  f.tensors["actor.log_std.bias"].values[2] = -std::numeric_limits<float>::infinity();
  EXPECT_CONTAINS(load_error(f), "tensor 'actor.log_std.bias' has a non-finite value at index 2");
}

// --- the act loop ---------------------------------------------------------------------------

struct Served {
  std::vector<std::string> lines;
  long long answered = 0;
};

Served serve(const Policy& policy, const std::string& input) {
  std::istringstream in(input);
  std::ostringstream out;
  Served s;
  s.answered = policy::serve_actions(policy, in, out);
  std::istringstream replies(out.str());
  for (std::string line; std::getline(replies, line);) s.lines.push_back(line);
  return s;
}

std::string observation_line(const std::vector<float>& obs) {
  std::string line = "[";
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (i) line += ", ";
    line += nlohmann::json(obs[i]).dump();
  }
  line += "]";
  return line;
}

// An array of 11 values, the first being `first` as written.
std::string line_with_first(const std::string& first) {
  std::string line = "[";
  line += first;
  for (int i = 1; i < 11; ++i) line += ", 0.5";
  line += "]";
  return line;
}

Policy hopper_sized_policy() {
  const std::string path = scratch_path("policy.safetensors");
  policy::save_actor(path, random_actor(11, 3, {16, 16}));
  return Policy::load(path);
}

TEST(ActLoop, EveryLineGetsExactlyOneAnswerAndTheLoopGoesOn) {
  const Policy policy = hopper_sized_policy();
  std::vector<float> obs(11);
  for (int i = 0; i < 11; ++i) obs[i] = 0.05f * float(i) - 0.3f;
  const std::string good = observation_line(obs);
  const std::vector<float> expected = policy.act(obs);

  const std::vector<std::string> lines = {
      good,                                      // 1
      "\xff",                                    // 2: one byte that is not UTF-8
      "   ",                                     // 3: blank
      "",                                        // 4: empty
      line_with_first("3.5e38"),                 // 5: a finite double beyond float
      line_with_first("1e300"),                  // 6
      line_with_first("-3.5e38"),                // 7
      line_with_first("1e400"),                  // 8: inf as a double
      good + "\r",                               // 9: a CRLF line ending
      "{\"observation\": " + good + "}",         // 10
      "[0.1, \"\xc3\", 2]",                      // 11: bad UTF-8 inside a string
      std::string("[1, 2]\0 trailing", 16),      // 12: a NUL byte
      std::string(50, '[') + std::string(50, ']'),  // 13: deep nesting
      "[1, 2, 3]",                               // 14: wrong length
      "{\"obs\": [1]}",                          // 15: an object with another key than "observation"
      line_with_first("true"),                   // 16
      line_with_first("3.4028235e38"),           // 17: FLT_MAX as a client prints it: accepted
      "\r",                                      // 18
      good,                                      // 19: no final newline
  };
  std::string input;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    input += lines[i];
    if (i + 1 < lines.size()) input += '\n';
  }
  const Served s = serve(policy, input);
  ASSERT_EQ(s.answered, static_cast<long long>(lines.size()));
  ASSERT_EQ(s.lines.size(), lines.size());
  std::vector<nlohmann::json> replies;
  for (const std::string& reply : s.lines) replies.push_back(nlohmann::json::parse(reply));  // valid JSON each
  auto error_of = [&](int line_number) {
    const nlohmann::json& r = replies[line_number - 1];
    if (!r.is_object() || !r.contains("error")) return std::string("(no error: ") + r.dump() + ")";
    return r["error"].get<std::string>();
  };
  for (int n : {1, 9, 10, 19}) {
    ASSERT_TRUE(replies[n - 1].is_array()) << n << ": " << s.lines[n - 1];
    EXPECT_EQ(replies[n - 1].get<std::vector<float>>(), expected) << n;
  }
  // Whatever the network makes of it, FLT_MAX's shortest form is no range error.
  EXPECT_EQ(error_of(17).find("float range"), std::string::npos) << s.lines[16];
  EXPECT_CONTAINS(error_of(2), "line 2: not valid JSON");
  EXPECT_CONTAINS(error_of(2), "\\xff");
  EXPECT_CONTAINS(error_of(3), "line 3: empty line");
  EXPECT_CONTAINS(error_of(4), "line 4: empty line");
  EXPECT_CONTAINS(error_of(5), "line 5: observation[0] = 3.5e+38 is beyond the float range");
  EXPECT_CONTAINS(error_of(6), "line 6: observation[0] = 1e+300 is beyond the float range");
  EXPECT_CONTAINS(error_of(7), "line 7: observation[0] = -3.5e+38 is beyond the float range");
  EXPECT_CONTAINS(error_of(8), "line 8: ");
  EXPECT_CONTAINS(error_of(11), "line 11: not valid JSON");
  EXPECT_CONTAINS(error_of(12), "line 12: a NUL byte at column 7");
  EXPECT_CONTAINS(error_of(13), "line 13: nested deeper");
  EXPECT_CONTAINS(error_of(14), "line 14: expected an array of 11 numbers, got an array of 3");
  EXPECT_CONTAINS(error_of(15), "line 15: unknown key 'obs' (an object line is {\"observation\": [...]})");
  EXPECT_CONTAINS(error_of(16), "line 16: observation[0] is a boolean, not a number");
  EXPECT_CONTAINS(error_of(18), "line 18: empty line");
  EXPECT_CONTAINS(error_of(6), "(magnitude at most 3.4028235e+38)");
}

TEST(ActLoop, AnEndlessLineIsRefusedWithoutHoldingIt) {
  const Policy policy = hopper_sized_policy();
  const std::size_t limit = policy::max_act_line_bytes(policy);
  std::string input(limit + 100, ' ');
  input += "\n[1]\n";
  const Served s = serve(policy, input);
  ASSERT_EQ(s.lines.size(), 2u);
  EXPECT_CONTAINS(s.lines[0], "line 1: longer than " + std::to_string(limit) + " bytes");
  EXPECT_CONTAINS(s.lines[1], "line 2: expected an array of 11 numbers");
}

TEST(ActLoop, ANonFiniteActionIsNeverPrinted) {
  // Finite weights that overflow: both hidden units reach +inf for a large observation, and
  // the mean head subtracts one from the other (inf - inf = NaN).
  nn::TanhGaussianActor<float> actor(2, 1, {2});
  const nn::MlpShape& shape = actor.shape;
  for (int k = 0; k < 4; ++k) actor.params[shape.weight_offset[0] + k] = 1e38f;
  actor.params[shape.weight_offset[1] + 0 * 2 + 0] = 1.0f;   // mean head, unit 0
  actor.params[shape.weight_offset[1] + 1 * 2 + 0] = -1.0f;  // mean head, unit 1
  const std::string path = scratch_path("overflowing.safetensors");
  policy::save_actor(path, actor);
  const Policy policy = Policy::load(path);
  const Served s = serve(policy, "[3e38, 3e38]\n[0.5, 0.25]\n");
  ASSERT_EQ(s.lines.size(), 2u);
  EXPECT_CONTAINS(s.lines[0], "line 1: the policy's action[0] is not finite");
  EXPECT_EQ(s.lines[0].find("null"), std::string::npos) << s.lines[0];
  EXPECT_TRUE(nlohmann::json::parse(s.lines[1]).is_array()) << s.lines[1];
}

// A small fuzz pass: random bytes, biased towards JSON's characters, give one line of valid
// JSON each and never throw.
TEST(ActLoop, RandomBytesAlwaysGetOneLineOfValidJson) {
  const Policy policy = hopper_sized_policy();
  Rng rng(11, "fuzz");
  const char kAlphabet[] = "[]{},:.-+eE0123456789 \"\\nultrfas\t\r\x00\xff\xc3\xa9";
  const std::string alphabet(kAlphabet, sizeof kAlphabet - 1);
  for (int trial = 0; trial < 3000; ++trial) {
    std::string line;
    const int length = int(rng.uniform(0, 60));
    for (int i = 0; i < length; ++i) {
      if (rng.uniform(0, 1) < 0.8) line += alphabet[std::size_t(rng.uniform(0, double(alphabet.size()))) % alphabet.size()];
      else line += static_cast<char>(int(rng.uniform(0, 256)) & 0xff);
    }
    if (rng.uniform(0, 1) < 0.3) line = line_with_first(line);
    std::string reply;
    ASSERT_NO_THROW(reply = policy::answer_act_line(policy, line, trial + 1));
    EXPECT_EQ(reply.find('\n'), std::string::npos);
    EXPECT_EQ(first_invalid_utf8(reply), std::string::npos);
    EXPECT_TRUE(nlohmann::json::accept(reply)) << reply;
  }
}

}  // namespace
}  // namespace edac
