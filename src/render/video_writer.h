// Video files from RGB frames: Debian's ffmpeg as a pipe (raw RGB in, H.264 MP4 or a
// palette-optimised GIF out), written to a temporary file and renamed at the end, so a failed
// render leaves any existing file as it was.
#pragma once
#include <cstdint>
#include <string>
#include <sys/types.h>

#include "core/temporary_files.h"

namespace edac::render {

class VideoWriter {
 public:
  // `path` ends in .mp4 or .gif. Throws edac::Error for another extension or when ffmpeg cannot
  // be started (naming the Debian package).
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();  // an unfinished video is removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // One frame of width × height RGB bytes, rows bottom to top (as OpenGL reads them).
  void add_frame(const std::uint8_t* rgb);
  // Ends the stream, waits for ffmpeg, and moves the file into place. Throws if ffmpeg failed.
  void finish();
  long long frames() const { return frames_; }

 private:
  std::string path_;
  TemporaryFileName temporary_;  // ffmpeg's output until finish(); removed if a signal ends edac
  int width_, height_;
  int pipe_ = -1;
  pid_t pid_ = 0;
  long long frames_ = 0;
};

}  // namespace edac::render
