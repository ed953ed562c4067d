// Numbers in metrics.csv, progress lines and checkpoint metadata: the shortest text that reads
// back to the same double, exactly as the JSON rows write it (so the CSV and JSONL agree).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace edac::train {

inline std::string format_number(double v) { return nlohmann::json(v).dump(); }

}  // namespace edac::train
