// One error type for the whole engine: what went wrong and where (file, key, row, flag, step).
// The command line prints it as "edac: error: <message>" and exits 1.
#pragma once
#include <stdexcept>
#include <string>

namespace edac {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A non-finite quantity appeared during training. Training stops; `step` and `quantity`
// say where, so the user can resume from the last checkpoint with other settings.
class NonFiniteError : public Error {
 public:
  NonFiniteError(long long step, const std::string& quantity);
  long long step() const { return step_; }
  const std::string& quantity() const { return quantity_; }

 private:
  long long step_;
  std::string quantity_;
};

// e.what() without a library's leading "[tag] " (nlohmann's "[json.exception.parse_error.101] "),
// for messages a user reads.
inline std::string untagged_message(const std::exception& e) {
  const std::string what = e.what();
  const auto tag_end = what.find("] ");
  return what.rfind('[', 0) == 0 && tag_end != std::string::npos ? what.substr(tag_end + 2) : what;
}

// Throws Error(message) when `condition` is false. For checks at API boundaries.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}
// The same for a literal message: nothing is built unless it fails, so a check in an update
// allocates nothing.
inline void require(bool condition, const char* message) {
  if (!condition) throw Error(message);
}

}  // namespace edac
