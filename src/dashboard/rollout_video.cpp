#include "dashboard/rollout_video.h"

#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "core/scratch_folder.h"
#include "render/episode_video.h"

namespace edac::dashboard {
namespace fs = std::filesystem;

namespace {

// The last few videos by what they show: the checkpoint file (its path, size and time: a
// checkpoint rewritten under the same name is another video) and the seed.
constexpr std::size_t kKeptVideos = 4;
std::mutex render_lock;  // held while rendering and while the list is read or changed
std::deque<std::pair<std::string, std::string>> kept;  // (key, MP4 bytes), newest first

std::string key_of(const RolloutTarget& t) {
  std::error_code ec;
  const auto size = fs::file_size(t.checkpoint_path, ec);
  const auto time = fs::last_write_time(t.checkpoint_path, ec).time_since_epoch().count();
  return t.checkpoint_path + "\n" + std::to_string(size) + "\n" + std::to_string(time) + "\n" + t.run.config.env_name +
         "\n" + std::to_string(t.seed);
}

std::string render(const RolloutTarget& t) {
  const ScratchFolder folder("edac-video");
  render::VideoOptions video;
  video.policy_file = t.checkpoint_path;
  video.env = t.run.config.env_name;
  video.out = (folder.path() / "rollout.mp4").string();
  video.width = 480;
  video.height = 320;
  video.seed = t.seed;
  render::write_episode_video(video);
  std::ifstream in(video.out, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in && !in.eof()) throw Error("cannot read back the rendered video");
  return bytes.str();
}

}  // namespace

Response rollout_video_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                                const std::string& seed) {
  auto target = rollout_target(root, run_id, checkpoint, seed);
  if (auto* error = std::get_if<Response>(&target)) return *error;
  const RolloutTarget& t = std::get<RolloutTarget>(target);
  const std::string key = key_of(t);
  std::lock_guard<std::mutex> hold(render_lock);
  for (const auto& [k, bytes] : kept)
    if (k == key) return {200, "video/mp4", bytes};
  try {
    std::string bytes = render(t);
    kept.emplace_front(key, bytes);
    if (kept.size() > kKeptVideos) kept.pop_back();
    return {200, "video/mp4", std::move(bytes)};
  } catch (const Error& e) {  // not a policy (a checkpoint being written), ffmpeg missing or failing
    return error_json(400, e.what());
  }
}

}  // namespace edac::dashboard
