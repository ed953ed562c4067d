// `edac render`: a policy's episodes as a video, each step's frame drawn by frame_renderer.h
// (MuJoCo's own renderer on a headless OpenGL context, from the model's "track" camera, which
// follows the robot's centre of mass from the side), with the episode, step and return so far
// in the top left corner; encoded by ffmpeg (video_writer.h). The episodes are the one rollout's
// (env::rollout) with the deterministic policy, so a video shows what `edac eval` scores.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "env/rollout.h"

namespace edac::render {

struct VideoOptions {
  std::string policy_file;  // an actor file or a checkpoint
  std::string env;          // empty: the file's metadata
  std::string out;          // .mp4 or .gif
  int episodes = 1;
  int width = 640, height = 480;
  std::uint64_t seed = 0;   // episode j is reset from env::episode_seed(seed, j), as edac eval does
};

struct VideoResult {
  std::string env;
  std::vector<env::EpisodeResult> episodes;
  long long frames = 0;  // one per env step
  double fps = 0;        // 1 / the env's dt: real time
};

VideoResult write_episode_video(const VideoOptions& options);

}  // namespace edac::render
