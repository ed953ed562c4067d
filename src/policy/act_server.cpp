#include "policy/act_server.h"

#include <charconv>
#include <cmath>
#include <istream>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <streambuf>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "io/safetensors.h"

namespace edac::policy {
namespace {

// A reply's numbers are actions in [-max_action, max_action]: nothing here nests deeper than
// {"observation": [...]}. Deeper input is refused while parsing, before it is built.
constexpr int kMaxLineDepth = 4;

// The magnitude from which a double rounds to infinity as a float: halfway between FLT_MAX
// (2^128 - 2^104) and 2^128. Anything below rounds to a finite float, so a client that prints
// FLT_MAX in its shortest form (3.4028235e+38, a little above FLT_MAX) is still understood.
const double kFloatOverflowThreshold = std::ldexp(1.0, 128) - std::ldexp(1.0, 103);

// The shortest text that reads back as `v` (3.5e+38, not 3.5000000000000001e+38).
template <class Real>
std::string shortest_text(Real v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

// "an array", "a string", "null": a JSON value's type as a message names it.
std::string with_article(const char* type_name) {
  const std::string name = type_name;
  if (name == "null") return name;
  std::string s = (name[0] == 'a' || name[0] == 'o') ? "an " : "a ";
  s += name;
  return s;
}

bool is_blank(std::string_view line) { return line.find_first_not_of(" \t") == std::string_view::npos; }

// The observation a line holds, into `observation` (observation_dim values); throws
// edac::Error or nlohmann::json::parse_error saying what is wrong with it.
void read_observation(std::string_view line, std::vector<float>& observation) {
  const int obs_dim = static_cast<int>(observation.size());
  auto limit_depth = [](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    using Event = nlohmann::json::parse_event_t;
    if ((event == Event::object_start || event == Event::array_start) && depth >= kMaxLineDepth)
      throw Error("nested deeper than " + std::to_string(kMaxLineDepth) + " levels");
    return true;
  };
  nlohmann::json in = nlohmann::json::parse(line, limit_depth);
  if (in.is_object()) {
    // {"observation": [...]} and nothing else: a misspelt or extra key is named, not ignored.
    for (const auto& [key, value] : in.items())
      if (key != "observation")
        throw Error("unknown key '" + printable(key) + "' (an object line is {\"observation\": [...]})");
    if (!in.contains("observation")) throw Error("an object line needs the key \"observation\": {\"observation\": [...]}");
    nlohmann::json inner = std::move(in["observation"]);
    in = std::move(inner);
  }
  if (!in.is_array() || static_cast<int>(in.size()) != obs_dim) {
    std::string message = "expected an array of ";
    message += std::to_string(obs_dim);
    message += " numbers, got ";
    if (in.is_array()) {
      message += "an array of ";
      message += std::to_string(in.size());
    } else {
      message += with_article(in.type_name());
    }
    throw Error(message);
  }
  for (int i = 0; i < obs_dim; ++i) {
    const std::string where = "observation[" + std::to_string(i) + "]";
    if (!in[i].is_number()) throw Error(where + " is " + with_article(in[i].type_name()) + ", not a number");
    const double v = in[i].get<double>();
    if (!std::isfinite(v)) throw Error(where + " is not finite");
    if (std::fabs(v) >= kFloatOverflowThreshold)
      throw Error(where + " = " + shortest_text(v) + " is beyond the float range (magnitude at most " +
                  shortest_text(std::numeric_limits<float>::max()) + ")");
    observation[i] = static_cast<float>(v);
  }
}

// The action array for a line, as JSON; throws what read_observation throws, or edac::Error.
nlohmann::json action_reply(const Policy& policy, std::string_view line) {
  if (line.size() > max_act_line_bytes(policy))
    throw Error("longer than " + std::to_string(max_act_line_bytes(policy)) + " bytes");
  if (is_blank(line)) throw Error("empty line (expected a JSON array of observation values)");
  // nlohmann's lexer takes a NUL byte for the end of its input and would ignore what follows.
  if (const auto nul = line.find('\0'); nul != std::string_view::npos)
    throw Error("a NUL byte at column " + std::to_string(nul + 1));
  std::vector<float> observation(policy.observation_dim()), action(policy.action_dim());
  read_observation(line, observation);
  policy.act(observation, action);
  for (std::size_t k = 0; k < action.size(); ++k)
    if (!std::isfinite(action[k]))  // finite weights, finite input: only an overflow inside the network
      throw Error("the policy's action[" + std::to_string(k) +
                  "] is not finite (the observation's values overflow the network)");
  return nlohmann::json(action);
}

nlohmann::json error_reply(long long line_number, std::string_view problem) {
  std::string message = "line ";
  message += std::to_string(line_number);
  message += ": ";
  message += escape_invalid_utf8(problem);
  return nlohmann::json{{"error", std::move(message)}};
}

// Reads to the next '\n' (dropped) or the end of input, keeping at most `limit` bytes of the
// line (the rest of a longer one is read and dropped). False at the end of input.
bool read_line(std::streambuf& input, std::string& line, std::size_t limit) {
  using Traits = std::streambuf::traits_type;
  line.clear();
  Traits::int_type c = input.sbumpc();
  if (Traits::eq_int_type(c, Traits::eof())) return false;
  while (!Traits::eq_int_type(c, Traits::eof()) && Traits::to_char_type(c) != '\n') {
    if (line.size() < limit) line.push_back(Traits::to_char_type(c));
    c = input.sbumpc();
  }
  return true;
}

}  // namespace

std::size_t max_act_line_bytes(const Policy& policy) {
  return (std::size_t(1) << 20) + 64 * static_cast<std::size_t>(policy.observation_dim());
}

std::string answer_act_line(const Policy& policy, std::string_view line, long long line_number) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  nlohmann::json reply;
  try {
    reply = action_reply(policy, line);
  } catch (const nlohmann::json::parse_error& e) {
    std::string problem = "not valid JSON: ";
    problem += untagged_message(e);
    reply = error_reply(line_number, problem);
  } catch (const std::exception& e) {
    reply = error_reply(line_number, untagged_message(e));
  } catch (...) {
    reply = error_reply(line_number, "unexpected failure");
  }
  // Every string in the reply is valid UTF-8 by now; `replace` keeps dump from ever throwing.
  return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

long long serve_actions(const Policy& policy, std::istream& in, std::ostream& out) {
  std::streambuf* input = in.rdbuf();
  if (!input) return 0;
  // One byte past the limit is kept, so that answer_act_line sees the line is too long.
  const std::size_t keep = max_act_line_bytes(policy) + 1;
  std::string line;
  long long answered = 0;
  while (read_line(*input, line, keep)) {
    ++answered;
    out << answer_act_line(policy, line, answered) << '\n' << std::flush;
    if (!out) break;
  }
  return answered;
}

}  // namespace edac::policy
