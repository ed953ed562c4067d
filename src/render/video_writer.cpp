#include "render/video_writer.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/error.h"

extern char** environ;

namespace edac::render {
namespace fs = std::filesystem;

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), temporary_(temporary_name_of(path)), width_(width), height_(height) {
  const std::string ext = fs::path(path).extension().string();
  require(ext == ".mp4" || ext == ".gif", "video file '" + path + "' must end in .mp4 or .gif");
  require(width >= 16 && height >= 16 && width % 2 == 0 && height % 2 == 0,
          "video size " + std::to_string(width) + "x" + std::to_string(height) + " must be even and at least 16x16 (H.264's 4:2:0)");
  char size[32], rate[32];
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::snprintf(rate, sizeof rate, "%.6f", fps);
  std::vector<std::string> argv = {"ffmpeg", "-nostdin", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                                   "-s", size, "-r", rate, "-i", "pipe:0"};
  if (ext == ".mp4") {
    // yuv420p: what every player decodes; +faststart: playable while it downloads.
    for (const char* a : {"-vf", "vflip", "-c:v", "libx264", "-preset", "veryfast", "-crf", "20", "-pix_fmt", "yuv420p",
                          "-movflags", "+faststart", "-f", "mp4"})
      argv.push_back(a);
  } else {
    // GIF counts time in hundredths of a second: above 50 fps (hopper's and walker's 125) frames
    // are dropped to 50 so that it still plays in real time.
    std::string filter = fps > 50 ? "fps=50,vflip" : "vflip";
    filter += ",split[a][b];[a]palettegen[p];[b][p]paletteuse";
    for (const std::string& a : {std::string("-vf"), filter, std::string("-f"), std::string("gif")}) argv.push_back(a);
  }
  argv.push_back(temporary_.path());

  int fds[2];
  // Close-on-exec: another render's ffmpeg (the dashboard renders on several threads) must not
  // inherit this pipe's writing end, or this ffmpeg never sees the end of its input.
  require(::pipe2(fds, O_CLOEXEC) == 0, std::string("cannot make a pipe to ffmpeg: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const int err = ::posix_spawnp(&pid_, "ffmpeg", &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (err != 0) {
    ::close(fds[1]);
    pid_ = 0;
    throw Error(err == ENOENT ? std::string("writing a video needs ffmpeg (Debian package ffmpeg), not found on PATH")
                              : "cannot run ffmpeg: " + std::string(std::strerror(err)));
  }
  pipe_ = fds[1];
  // A dying ffmpeg must be an error here, not a SIGPIPE that ends edac.
  std::signal(SIGPIPE, SIG_IGN);
}

void VideoWriter::add_frame(const std::uint8_t* rgb) {
  std::size_t left = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3;
  const std::uint8_t* p = rgb;
  while (left > 0) {
    const ssize_t n = ::write(pipe_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error("ffmpeg stopped taking frames (writing " + path_ + "): " + std::strerror(errno));
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ++frames_;
}

void VideoWriter::finish() {
  ::close(pipe_);
  pipe_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = 0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw Error("ffmpeg failed writing " + path_);
  std::error_code ec;
  fs::rename(temporary_.path(), path_, ec);
  if (ec) throw Error("cannot move the video into place at " + path_ + ": " + ec.message());
}

VideoWriter::~VideoWriter() {
  if (pipe_ >= 0) ::close(pipe_);
  if (pid_ > 0) {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  std::error_code ec;
  fs::remove(temporary_.path(), ec);
}

}  // namespace edac::render
