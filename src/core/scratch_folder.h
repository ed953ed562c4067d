// A folder of its own under the system's temporary folder, removed with everything in it
// however the work in it ends: where a tool (ffmpeg, node) writes a file edac then reads.
#pragma once
#include <stdlib.h>

#include <filesystem>
#include <string>

#include "core/error.h"

namespace edac {

class ScratchFolder {
 public:
  // `prefix`: the folder's name before its random part ("edac-video").
  explicit ScratchFolder(const std::string& prefix) {
    std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
    require(::mkdtemp(pattern.data()) != nullptr,
            "cannot make a temporary folder in " + std::filesystem::temp_directory_path().string());
    path_ = pattern;
  }
  ~ScratchFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace edac
