#include "render/episode_video.h"

#include <cstdio>
#include <map>

#include "core/error.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "render/frame_renderer.h"
#include "render/video_writer.h"

namespace edac::render {

VideoResult write_episode_video(const VideoOptions& o) {
  require(o.episodes >= 1, "--episodes must be at least 1");
  std::map<std::string, std::string> meta;
  const nn::TanhGaussianActor<float> actor = policy::load_actor(o.policy_file, &meta);
  const std::string env_name = !o.env.empty() ? o.env : meta.count("env") ? meta["env"] : "";
  require(!env_name.empty(), o.policy_file + ": the file names no env; pass --env NAME");
  const auto env = env::make_env(env_name);
  require(env->spec().obs_dim == actor.obs_dim && env->spec().act_dim == actor.act_dim,
          o.policy_file + ": the policy maps " + std::to_string(actor.obs_dim) + " -> " + std::to_string(actor.act_dim) +
              ", but " + env->spec().name + " has " + std::to_string(env->spec().obs_dim) + " -> " +
              std::to_string(env->spec().act_dim));
  eval::ActorPolicy policy(actor, /*stochastic=*/false);

  VideoResult result;
  result.env = env->spec().name;
  result.fps = 1.0 / env->spec().dt;
  // The video file is opened first: a bad name or a missing ffmpeg is said before any work.
  VideoWriter video(o.out, o.width, o.height, result.fps);
  FrameRenderer renderer(env->model(), o.width, o.height);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height) * 3);

  for (int episode = 0; episode < o.episodes; ++episode) {
    double episode_return = 0;
    result.episodes.push_back(env::rollout(*env, policy, env::episode_seed(o.seed, episode), [&](const env::StepRecord& s) {
      episode_return += s.result->reward;
      char values[96];
      std::snprintf(values, sizeof values, "%d of %d\n%d\n%.1f", episode + 1, o.episodes, s.t, episode_return);
      renderer.draw(env->data(), rgb.data(), "episode\nstep\nreturn", values);
      video.add_frame(rgb.data());
      return true;
    }));
  }
  video.finish();
  result.frames = video.frames();
  return result;
}

}  // namespace edac::render
