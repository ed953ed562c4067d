// The robots as MuJoCo places them: every capsule's ends and radius and every joint's anchor in
// the side view (x forward, z up; all three robots move in that plane), computed by MuJoCo's own
// forward kinematics on the real model. The pose figure draws it for joint angles from sliders;
// the rollout viewer draws one per step.
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"
#include "env/environment.h"

namespace edac::dashboard {

// The side view of `env` in its current state:
//   {"geoms": [{"name", "body", "from": [x, z], "to": [x, z], "radius"}...]  (capsules; a sphere has from == to)
//    "joints": [{"name", "anchor": [x, z], "angle"}...]}                      (the hinges, root excluded)
nlohmann::json side_view(env::Environment& env);

// The model's hinge joints that the pose figure sets ({"name", "min", "max", "initial"} in
// radians; the root's own hinge, rooty, has no range), then side_view at the initial pose with
// each named angle of `angles` set (radians) and mj_forward. Throws BadPoseRequest for an
// unknown joint or an angle that is not finite.
nlohmann::json pose(const std::string& env_name, const std::map<std::string, double>& angles);

class BadPoseRequest : public Error {
 public:
  using Error::Error;
};

}  // namespace edac::dashboard
