// Helpers more than one command group uses.
#pragma once
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace edac::cli {

// Numeric checks that say what is wanted ("must be > 0, got 0"): CLI11 2.1's PositiveNumber
// and NonNegativeNumber print their bounds as 300-digit doubles.
CLI::Validator positive();
CLI::Validator non_negative();

// The names --precision takes: those nn::parse_precision reads (fp32, bf16).
CLI::Validator precision_choice();

// "256,256" -> {256, 256}; throws edac::Error naming `flag` unless every item is a positive int.
std::vector<int> parse_int_list(const std::string& text, const std::string& flag);

// A policy file from an actor file, a checkpoint, or a run directory (its newest checkpoint,
// or best.safetensors with `best`). Throws edac::Error naming what is missing.
std::string resolve_policy_file(const std::string& path, bool best);

}  // namespace edac::cli
