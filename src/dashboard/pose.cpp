#include "dashboard/pose.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <vector>

#include "core/text.h"

namespace edac::dashboard {

namespace {

// The root's joints: the slides along x and z and the pitch of the whole body.
bool is_root_joint(const std::string& name) { return name == "rootx" || name == "rootz" || name == "rooty"; }

std::string name_of(const mjModel* m, int type, int id) {
  const char* n = mj_id2name(m, type, id);
  return n ? n : "";
}

}  // namespace

nlohmann::json side_view(env::Environment& env) {
  const mjModel* m = env.model();
  const mjData* d = env.data();
  nlohmann::json geoms = nlohmann::json::array(), joints = nlohmann::json::array();
  for (int g = 0; g < m->ngeom; ++g) {
    const int type = m->geom_type[g];
    if (type != mjGEOM_CAPSULE && type != mjGEOM_SPHERE) continue;  // the floor plane is the ground line
    const double* c = d->geom_xpos + 3 * g;
    const double* r = d->geom_xmat + 9 * g;  // row-major: column 2 is the geom's local z axis
    const double half = type == mjGEOM_CAPSULE ? m->geom_size[3 * g + 1] : 0.0;
    const double ax = r[2] * half, az = r[8] * half;
    geoms.push_back({{"name", name_of(m, mjOBJ_GEOM, g)},
                     {"body", name_of(m, mjOBJ_BODY, m->geom_bodyid[g])},
                     {"from", {c[0] - ax, c[2] - az}},
                     {"to", {c[0] + ax, c[2] + az}},
                     {"radius", m->geom_size[3 * g]}});
  }
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = name_of(m, mjOBJ_JOINT, j);
    if (m->jnt_type[j] != mjJNT_HINGE || is_root_joint(name)) continue;
    const double* a = d->xanchor + 3 * j;
    joints.push_back({{"name", name}, {"anchor", {a[0], a[2]}}, {"angle", d->qpos[m->jnt_qposadr[j]]}});
  }
  return {{"geoms", geoms}, {"joints", joints}};
}

nlohmann::json pose(const std::string& env_name, const std::map<std::string, double>& angles) {
  const auto env = env::make_env(env_name);
  const mjModel* m = env->model();
  env::State state = env->state();
  nlohmann::json controls = nlohmann::json::array();
  std::vector<std::string> names;
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = name_of(m, mjOBJ_JOINT, j);
    if (m->jnt_type[j] != mjJNT_HINGE || is_root_joint(name)) continue;
    names.push_back(name);
    controls.push_back({{"name", name}, {"min", m->jnt_range[2 * j]}, {"max", m->jnt_range[2 * j + 1]},
                        {"initial", m->qpos0[m->jnt_qposadr[j]]}});
  }
  for (const auto& [name, angle] : angles) {
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (j < 0 || m->jnt_type[j] != mjJNT_HINGE || is_root_joint(name)) {
      std::string message = "unknown joint '" + printable(name) + "' of " + env->spec().name;
      if (const std::string near = nearest(name, names); !near.empty()) message += "; did you mean '" + near + "'?";
      throw BadPoseRequest(message + " (joints: " + join(names) + ")");
    }
    if (!std::isfinite(angle)) throw BadPoseRequest("joint '" + name + "': the angle must be a finite number of radians");
    state.qpos[static_cast<std::size_t>(m->jnt_qposadr[j])] = angle;
  }
  env->set_state(state);
  nlohmann::json out = side_view(*env);
  out["env"] = env->spec().name;
  out["controls"] = controls;
  return out;
}

}  // namespace edac::dashboard
