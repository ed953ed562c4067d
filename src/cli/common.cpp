#include "cli/common.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/number_text.h"
#include "nn/gemm.h"
#include "train/train.h"

namespace edac::cli {
namespace fs = std::filesystem;

namespace {

// A value that is not a number passes here and is left to the option's own conversion.
CLI::Validator sign_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        double value = 0;
        const std::size_t used = read_number_prefix(text, value);
        if (used == 0 || used != text.size() || (zero_allowed ? value >= 0 : value > 0)) return std::string();
        return std::string(zero_allowed ? "must be ≥ 0" : "must be > 0") + ", got " + text;
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}

}  // namespace

CLI::Validator positive() { return sign_check(false); }
CLI::Validator non_negative() { return sign_check(true); }

CLI::Validator precision_choice() {
  return CLI::IsMember(std::vector<std::string>{nn::to_string(nn::Precision::fp32), nn::to_string(nn::Precision::bf16)});
}

std::vector<int> parse_int_list(const std::string& text, const std::string& flag) {
  std::vector<int> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || v < 1)
      throw Error(flag + ": '" + text + "' is not a comma-separated list of positive integers");
    values.push_back(v);
  }
  if (values.empty()) throw Error(flag + ": empty list");
  return values;
}

std::string resolve_policy_file(const std::string& path, bool best) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("'" + path + "' does not exist");
  if (!fs::is_directory(path, ec)) {
    if (best) throw Error("--best needs a run directory, not a file");
    return path;
  }
  if (best) {
    const fs::path p = fs::path(path) / "checkpoints" / "best.safetensors";
    if (!fs::exists(p, ec)) throw Error(path + ": no best checkpoint yet (nothing evaluated?)");
    return p.string();
  }
  const std::string newest = train::newest_checkpoint(path);
  if (newest.empty()) throw Error(path + ": no checkpoint in " + (fs::path(path) / "checkpoints").string());
  return newest;
}


}  // namespace edac::cli
