// A file a run appends rows to (metrics, timing), cut back on resume to the length its
// checkpoint recorded, so a resumed run's files equal an uninterrupted run's.
#pragma once
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "core/error.h"

namespace edac::io {

// The rows ('\n'-ended lines) in the first `bytes` bytes of a row file, or -1 when those bytes
// do not end with a whole row: what a checkpoint's recorded length must be checked against.
inline long long rows_in_prefix(const std::string& path, long long bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return bytes == 0 ? 0 : -1;
  long long rows = 0;
  int c = '\n';
  for (long long i = 0; i < bytes; ++i) {
    c = std::fgetc(f);
    if (c == EOF) break;
    rows += c == '\n';
  }
  std::fclose(f);
  return c == '\n' ? rows : -1;
}

class AppendFile {
 public:
  AppendFile(const std::string& path, long long truncate_to) : path_(path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (truncate_to >= 0 && fs::exists(path, ec)) {
      fs::resize_file(path, static_cast<std::uintmax_t>(truncate_to), ec);
      if (ec) throw Error("cannot truncate '" + path + "': " + ec.message());
    }
    file_ = std::fopen(path.c_str(), "ab");
    if (!file_) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  }
  ~AppendFile() {
    if (file_) std::fclose(file_);
  }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  void write(const std::string& text) {
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size())
      throw Error("cannot write '" + path_ + "': " + std::strerror(errno));
  }
  // Hands the rows written so far to the OS, so that readers (edac sweep status, the dashboard)
  // see them now; sync() also makes them durable, at checkpoints.
  void flush() {
    if (std::fflush(file_) != 0) throw Error("cannot write '" + path_ + "': " + std::strerror(errno));
  }
  long long sync() {
    if (std::fflush(file_) != 0 || ::fsync(fileno(file_)) != 0)
      throw Error("cannot write '" + path_ + "': " + std::strerror(errno));
    return static_cast<long long>(std::ftell(file_));
  }
  long long size() { return static_cast<long long>(std::ftell(file_)); }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

}  // namespace edac::io
