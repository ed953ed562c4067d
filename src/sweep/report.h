// `edac report`: a sweep's (or any runs') normalised scores as CORL and the paper report them,
// one row per task and one column per value of the group-by keys (the algorithm by default):
// "last" (the final evaluation), "best" (each seed's best), the mean of the last K
// evaluations, each as mean ± std over seeds with the seeds and updates behind it, beside the
// paper's and CORL's published numbers. It also writes the data of the figures (learning
// curves per group with mean ± std across seeds; final score against num_critics, eta and
// batch_size) as JSON and CSV, and draws each task's learning curves (with the published scores
// as reference lines) through the project's one plotting path (dashboard/figure.h).
#pragma once
#include <string>
#include <vector>

namespace edac::sweep {

struct ReportOptions {
  std::string out_dir = "report";
  std::string group_by;  // config keys, comma-separated; empty: the fewest that leave only seeds apart
  int last_k = 5;
  std::string formats = "md,csv,html";
};

struct ReportResult {
  std::string markdown;            // the tables, as report.md holds them
  std::vector<std::string> files;  // everything written
  std::vector<std::string> warnings;  // figures that could not be drawn, and why
};

// `inputs`: sweep directories (manifest.json) and run directories (config.yaml). Runs never
// started are left out with a note. Throws edac::Error naming a bad input or key.
ReportResult write_report(const std::vector<std::string>& inputs, const ReportOptions& options);

}  // namespace edac::sweep
