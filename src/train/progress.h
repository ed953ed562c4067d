// The progress display of a training run: a bar redrawn in place on a terminal, or a line per
// epoch, or nothing.
#pragma once
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "train/train.h"

namespace edac::train {

// "1h05m", "3m20s"; "?" when unknown.
std::string format_duration(double seconds);

class Progress {
 public:
  Progress(const std::string& mode, const TrainHooks& hooks) : hooks_(hooks) {
    bar_ = mode == "bar" || (mode == "auto" && ::isatty(2));
    quiet_ = mode == "none";
  }
  void update(long long done, long long total, double rate, double score) {
    if (!bar_ || quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(200) && done < total) return;
    last_ = now;
    const int width = 30;
    const int filled = total > 0 ? static_cast<int>(width * static_cast<double>(done) / total) : 0;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    char line[256];
    std::snprintf(line, sizeof line, "\r[%s] %lld/%lld updates  %.1f upd/s  ETA %s%s", bar.c_str(), done, total, rate,
                  format_duration(rate > 0 ? (total - done) / rate : NAN).c_str(),
                  std::isfinite(score) ? ("  score " + format_fixed(score)).c_str() : "");
    std::fprintf(stderr, "%s\x1b[K", line);
    std::fflush(stderr);
    drawn_ = true;
  }
  void line(const std::string& text) {
    if (quiet_) return;
    if (drawn_) std::fprintf(stderr, "\r\x1b[K");
    if (hooks_.message) hooks_.message(text);
    drawn_ = false;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }
  bool bar() const { return bar_; }

 private:
  static std::string format_fixed(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
  }
  const TrainHooks& hooks_;
  bool bar_ = false, quiet_ = false, drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace edac::train
