// The environments from Python with the Gymnasium API (edac.Env, edac.make), over
// env::make_env and env::Environment: the engine's own stepping, nothing re-implemented.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "env/environment.h"

namespace edac::python {

// The seeds of an env's episodes, as `edac env run --seed S` draws them: reset(seed=S) starts
// episode 0 of S (env::episode_seed(S, 0)), each later reset() the next episode of S; an env
// never given a seed uses S = 0.
class EpisodeSeeds {
 public:
  // Starts again from `seed` when given; returns the seed of the episode that starts.
  std::uint64_t next(std::optional<std::uint64_t> seed);

 private:
  std::uint64_t base_ = 0;
  int next_episode_ = 0;
};

// A Python seed (a non-negative int below 2^64, or None); anything else is refused by name.
std::optional<std::uint64_t> seed_argument(pybind11::handle seed);

// A frame as render::FrameRenderer draws it (width × height RGB, rows bottom to top, as OpenGL
// reads them) as Gymnasium's rgb_array: a (height, width, 3) uint8 array, rows top to bottom.
pybind11::array_t<std::uint8_t> image_array(const std::uint8_t* bottom_up, int width, int height);

// The env of an id that is an env name (hopper), a gym id (hopper-v2) or a D4RL id
// (hopper-medium-replay-v2); an id with another dataset kind (hopper-banana-v2) is refused,
// naming the kinds, rather than read as its env.
std::unique_ptr<env::Environment> make_env_of_id(const std::string& id);

// reset's `options`: None or an empty dict (the envs have none); anything else is refused by name.
void check_no_options(pybind11::handle options);

// The keys of a step's info dict, made once: the single env's info and the vector env's (which
// adds Gymnasium's "_key" masks beside them) use the same names.
struct InfoKeys {
  pybind11::str reward_forward{"reward_forward"}, reward_healthy{"reward_healthy"}, reward_ctrl{"reward_ctrl"},
      x_position_before{"x_position_before"}, x_position{"x_position"}, x_velocity{"x_velocity"},
      unstable{"unstable"}, elapsed_steps{"elapsed_steps"};
};
const InfoKeys& info_keys();

// The spec as a dict of its constants (id, dimensions, limits, timestep, reference scores).
pybind11::dict spec_dict(const env::EnvSpec& spec);

}  // namespace edac::python
