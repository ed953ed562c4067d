#include "render/episode_video.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "core/error.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "render/gl_context.h"
#include "render/video_writer.h"

namespace edac::render {

namespace {

// MuJoCo's scene and GPU-side context, freed in the right order (before the GL context).
struct MujocoRenderer {
  mjModel* sized = nullptr;  // a copy of the model with the offscreen buffer enlarged to the video's size
  mjvScene scene;
  mjrContext context;
  mjvOption option;
  mjvCamera camera;

  MujocoRenderer(const mjModel* model, int width, int height) {
    sized = mj_copyModel(nullptr, model);
    require(sized != nullptr, "cannot copy the MuJoCo model for rendering");
    sized->vis.global.offwidth = std::max(sized->vis.global.offwidth, width);
    sized->vis.global.offheight = std::max(sized->vis.global.offheight, height);
    mjv_defaultScene(&scene);
    mjr_defaultContext(&context);
    mjv_defaultOption(&option);
    mjv_defaultCamera(&camera);
    mjv_makeScene(sized, &scene, 2000);
    // Software rendering draws every shadow and reflection pass on the CPU: without them a
    // frame takes a fraction of the time, and the side view loses little.
    scene.flags[mjRND_SHADOW] = 0;
    scene.flags[mjRND_REFLECTION] = 0;
    mjr_makeContext(sized, &context, mjFONTSCALE_150);
    mjr_setBuffer(mjFB_OFFSCREEN, &context);
    require(context.offWidth >= width && context.offHeight >= height,
            "MuJoCo's offscreen buffer is " + std::to_string(context.offWidth) + "x" + std::to_string(context.offHeight) +
                ", smaller than the video");
    const int track = mj_name2id(model, mjOBJ_CAMERA, "track");
    if (track >= 0) {
      camera.type = mjCAMERA_FIXED;
      camera.fixedcamid = track;
    } else {  // a model without one: follow the first body from the side
      camera.type = mjCAMERA_TRACKING;
      camera.trackbodyid = 1;
      camera.distance = 4.0;
      camera.elevation = -20;
    }
  }
  ~MujocoRenderer() {
    mjr_freeContext(&context);
    mjv_freeScene(&scene);
    mj_deleteModel(sized);
  }
  MujocoRenderer(const MujocoRenderer&) = delete;
  MujocoRenderer& operator=(const MujocoRenderer&) = delete;
};

}  // namespace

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
  const GlContext gl;
  MujocoRenderer r(env->model(), o.width, o.height);
  const mjrRect viewport{0, 0, o.width, o.height};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height) * 3);

  for (int episode = 0; episode < o.episodes; ++episode) {
    double episode_return = 0;
    result.episodes.push_back(env::rollout(*env, policy, env::episode_seed(o.seed, episode), [&](const env::StepRecord& s) {
      episode_return += s.result->reward;
      mjv_updateScene(env->model(), env->data(), &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
      mjr_render(viewport, &r.scene, &r.context);
      char values[96];
      std::snprintf(values, sizeof values, "%d of %d\n%d\n%.1f", episode + 1, o.episodes, s.t, episode_return);
      mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, "episode\nstep\nreturn", values, &r.context);
      mjr_readPixels(rgb.data(), nullptr, viewport, &r.context);
      video.add_frame(rgb.data());
      return true;
    }));
  }
  video.finish();
  result.frames = video.frames();
  return result;
}

}  // namespace edac::render
