#include "dashboard/figure.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/data_file.h"
#include "core/error.h"
#include "core/scratch_folder.h"
#include "io/safetensors.h"

extern char** environ;

namespace edac::dashboard {
namespace fs = std::filesystem;

namespace {

// Runs `argv` (looked up on PATH) and waits; its stderr is the user's. Throws naming `package`
// when the program is not there.
void run_tool(const std::vector<std::string>& argv, const std::string& package) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int err = ::posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), environ);
  if (err == ENOENT) throw Error("drawing a figure needs '" + argv[0] + "' (Debian package " + package + "), not found on PATH");
  if (err != 0) throw Error("cannot run " + argv[0] + ": " + std::strerror(err));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(argv[0] + " failed drawing the figure (" +
                (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : std::string("killed")) + ")");
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// A private folder for the tool's input and output, removed however the drawing ends.

}  // namespace

void write_curve_figure(const nlohmann::json& curve_data, const std::string& out_path) {
  const std::string ext = fs::path(out_path).extension().string();
  require(ext == ".svg" || ext == ".png", "figure file '" + out_path + "' must end in .svg or .png");
  const std::string script = data_file("web/dist/plot.mjs");
  const ScratchFolder scratch("edac-figure");
  const fs::path input = scratch.path() / "curves.json", svg = scratch.path() / "figure.svg";
  {
    std::ofstream out(input, std::ios::binary);
    out << curve_data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    require(static_cast<bool>(out), "cannot write " + input.string());
  }
  run_tool({"node", script, input.string(), svg.string()}, "nodejs");
  fs::path result = svg;
  if (ext == ".png") {
    result = scratch.path() / "figure.png";
    // Twice the SVG's size, for sharp lines on a screen or in a document.
    run_tool({"rsvg-convert", "--zoom=2", "--background-color=white", "--output", result.string(), svg.string()}, "librsvg2-bin");
  }
  io::write_file_atomically(out_path, read_all(result));
}

}  // namespace edac::dashboard
