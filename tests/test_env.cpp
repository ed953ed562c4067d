// The environments against gym v2's rules and the tables of docs/environments.md.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "core/rng.h"
#include "env/environment.h"
#include "env/rollout.h"
#include "env/models.h"

namespace edac {
namespace {

using env::make_env;

TEST(Env, DimensionsAndTiming) {
  struct Expect {
    const char* name;
    int obs, act, nq, nv, frame_skip;
    double dt;
  };
  for (const Expect& e : {Expect{"halfcheetah", 17, 6, 9, 9, 5, 0.05}, Expect{"hopper", 11, 3, 6, 6, 4, 0.008},
                          Expect{"walker2d", 17, 6, 9, 9, 4, 0.008}}) {
    const auto s = make_env(e.name)->spec();
    EXPECT_EQ(s.obs_dim, e.obs) << e.name;
    EXPECT_EQ(s.act_dim, e.act) << e.name;
    EXPECT_EQ(s.nq, e.nq) << e.name;
    EXPECT_EQ(s.nv, e.nv) << e.name;
    EXPECT_EQ(s.frame_skip, e.frame_skip) << e.name;
    EXPECT_DOUBLE_EQ(s.dt, e.dt) << e.name;
    EXPECT_EQ(s.max_episode_steps, 1000);
    EXPECT_EQ(int(s.observation_names.size()), s.obs_dim);
    EXPECT_EQ(int(s.action_names.size()), s.act_dim);
  }
}

TEST(Env, D4rlIdsAndUnknownNames) {
  EXPECT_EQ(env::resolve_env_name("hopper-medium-v2"), "hopper");
  EXPECT_EQ(env::resolve_env_name("halfcheetah-medium-expert-v2"), "halfcheetah");
  EXPECT_EQ(env::resolve_env_name("walker2d"), "walker2d");
  try {
    make_env("ant-medium-v2");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known: halfcheetah, hopper, walker2d"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_env("hopperx"), Error);
}

// Observation = qpos[1:] then qvel (clipped to ±10 for hopper and walker), in joint order.
TEST(Env, ObservationLayoutAndClipping) {
  for (const char* name : {"halfcheetah", "hopper", "walker2d"}) {
    auto e = make_env(name);
    const auto s = e->spec();
    env::State st{std::vector<double>(s.nq), std::vector<double>(s.nv)};
    for (int i = 0; i < s.nq; ++i) st.qpos[i] = 0.01 * (i + 1);
    for (int i = 0; i < s.nv; ++i) st.qvel[i] = -0.1 * (i + 1);
    st.qvel[1] = 15.0;  // outside ±10
    e->set_state(st);
    const auto obs = e->observation();
    const bool clipped = std::string(name) != "halfcheetah";
    for (int i = 1; i < s.nq; ++i) EXPECT_EQ(obs[i - 1], st.qpos[i]) << name << " qpos " << i;
    for (int i = 0; i < s.nv; ++i) {
      const double expected = clipped ? std::clamp(st.qvel[i], -10.0, 10.0) : st.qvel[i];
      EXPECT_EQ(obs[s.nq - 1 + i], expected) << name << " qvel " << i;
    }
  }
}

// Each action drives the joint of the same name, and only that one, in the documented order.
TEST(Env, ActionOrderDrivesTheNamedJoints) {
  for (const char* name : {"halfcheetah", "hopper", "walker2d"}) {
    auto e = make_env(name);
    const mjModel* m = e->model();
    mjData* d = e->data();
    const auto s = e->spec();
    for (int k = 0; k < s.act_dim; ++k) {
      const int joint = m->actuator_trnid[2 * k];
      const std::string joint_name = mj_id2name(m, mjOBJ_JOINT, joint);
      EXPECT_EQ(joint_name.rfind(s.action_names[k], 0), 0u) << name << " actuator " << k << " drives " << joint_name;
      e->reset(1);
      for (int j = 0; j < s.act_dim; ++j) d->ctrl[j] = j == k ? 1.0 : 0.0;
      mj_forward(m, d);
      for (int dof = 0; dof < m->nv; ++dof) {
        if (dof == m->jnt_dofadr[joint]) {
          EXPECT_GT(std::abs(d->qfrc_actuator[dof]), 1.0) << name << " " << k;
        } else {
          EXPECT_EQ(d->qfrc_actuator[dof], 0.0) << name << " " << k << " dof " << dof;
        }
      }
    }
  }
}

// reward = (x' − x)/dt + alive − w · Σ clip(a)², recomputed from the states around each step.
TEST(Env, RewardMatchesTheFormulaFromStatesBeforeAndAfter) {
  for (const char* name : {"halfcheetah", "hopper", "walker2d"}) {
    auto e = make_env(name);
    const auto s = e->spec();
    e->reset(4);
    Rng rng(4, "test_actions");
    for (int t = 0; t < 15; ++t) {
      std::vector<double> a(s.act_dim);
      for (auto& x : a) x = rng.uniform(-1.6, 1.6);  // partly outside [−1, 1]
      const double x_before = e->state().qpos[0];
      const auto r = e->step(a);
      const double x_after = e->state().qpos[0];
      double cost = 0;
      for (double x : a) cost += std::clamp(x, -1.0, 1.0) * std::clamp(x, -1.0, 1.0);
      const double alive = std::string(name) == "halfcheetah" ? 0.0 : 1.0;
      const double weight = std::string(name) == "halfcheetah" ? 0.1 : 1e-3;
      EXPECT_NEAR(r.reward, (x_after - x_before) / s.dt + alive - weight * cost, 1e-12) << name << " step " << t;
      EXPECT_EQ(r.x_before, x_before);
      EXPECT_EQ(r.x_after, x_after);
      if (r.done()) break;
    }
  }
}

TEST(Env, ClippedActionsActLikeTheirClippedValues) {
  auto a = make_env("walker2d"), b = make_env("walker2d");
  a->reset(9);
  b->reset(9);
  const std::vector<double> big = {3, -7, 1.5, -1.2, 0.3, 100}, clipped = {1, -1, 1, -1, 0.3, 1};
  const auto ra = a->step(big), rb = b->step(clipped);
  EXPECT_EQ(ra.observation, rb.observation);
  EXPECT_EQ(ra.reward, rb.reward);
}

env::State standing(env::Environment& e) {
  e.reset(0);
  auto s = e.state();
  std::fill(s.qvel.begin(), s.qvel.end(), 0.0);
  return s;
}

bool healthy_with(env::Environment& e, int qpos_index, double value, int qvel_index = -1, double qvel_value = 0) {
  auto s = standing(e);
  if (qpos_index >= 0) s.qpos[qpos_index] = value;
  if (qvel_index >= 0) s.qvel[qvel_index] = qvel_value;
  e.set_state(s);
  return e.healthy();
}

TEST(Env, HopperHealthyBoundsAreStrict) {
  auto e = make_env("hopper");
  const double eps = 1e-9;
  EXPECT_TRUE(healthy_with(*e, 1, 0.7 + eps));
  EXPECT_FALSE(healthy_with(*e, 1, 0.7));
  EXPECT_TRUE(healthy_with(*e, 2, 0.2 - eps));
  EXPECT_FALSE(healthy_with(*e, 2, 0.2));
  EXPECT_TRUE(healthy_with(*e, 2, -0.2 + eps));
  EXPECT_FALSE(healthy_with(*e, 2, -0.2));
  EXPECT_TRUE(healthy_with(*e, 3, -100 + eps));  // |s[2:]| < 100 on joint angles
  EXPECT_FALSE(healthy_with(*e, 3, -100));
  EXPECT_TRUE(healthy_with(*e, -1, 0, 0, 100 - eps));  // and on every velocity (unclipped)
  EXPECT_FALSE(healthy_with(*e, -1, 0, 0, 100));
  EXPECT_FALSE(healthy_with(*e, -1, 0, 4, -100));
  EXPECT_TRUE(healthy_with(*e, 0, 1e6));  // rootx is not checked
  EXPECT_FALSE(healthy_with(*e, 4, std::numeric_limits<double>::quiet_NaN()));
}

TEST(Env, WalkerHealthyBoundsAreStrict) {
  auto e = make_env("walker2d");
  const double eps = 1e-9;
  EXPECT_TRUE(healthy_with(*e, 1, 0.8 + eps));
  EXPECT_FALSE(healthy_with(*e, 1, 0.8));
  EXPECT_TRUE(healthy_with(*e, 1, 2.0 - eps));
  EXPECT_FALSE(healthy_with(*e, 1, 2.0));
  EXPECT_TRUE(healthy_with(*e, 2, 1.0 - eps));
  EXPECT_FALSE(healthy_with(*e, 2, 1.0));
  EXPECT_TRUE(healthy_with(*e, 2, -1.0 + eps));
  EXPECT_FALSE(healthy_with(*e, 2, -1.0));
  EXPECT_TRUE(healthy_with(*e, -1, 0, 3, 1e4));  // v2 checks no velocities
  EXPECT_FALSE(healthy_with(*e, 1, std::numeric_limits<double>::quiet_NaN()));
}

TEST(Env, HalfCheetahNeverTerminates) {
  auto e = make_env("halfcheetah");
  EXPECT_TRUE(healthy_with(*e, 1, -5.0));
  EXPECT_TRUE(healthy_with(*e, 2, 3.0));
}

TEST(Env, TerminalStepStillPaysTheAliveBonus) {
  for (const char* name : {"hopper", "walker2d"}) {
    auto e = make_env(name);
    auto s = standing(*e);
    // Torso angle just inside the healthy range and turning out of it within one step.
    s.qpos[2] = std::string(name) == "hopper" ? 0.1995 : 0.9995;
    s.qvel[2] = 2.0;
    e->reset(0);
    e->set_state(s);
    const auto r = e->step(std::vector<double>(e->spec().act_dim, 0.0));
    ASSERT_TRUE(r.terminated) << name;
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.terms.healthy, 1.0) << name;
    EXPECT_NEAR(r.reward, r.terms.forward + 1.0 - r.terms.ctrl_cost, 1e-12);
    EXPECT_THROW(e->step(std::vector<double>(e->spec().act_dim, 0.0)), Error) << "stepping past the end";
  }
}

TEST(Env, TruncationAtStep1000IsNotATerminal) {
  auto e = make_env("halfcheetah");
  e->reset(2);
  const std::vector<double> zero(6, 0.0);
  for (int t = 1; t < 1000; ++t) {
    const auto r = e->step(zero);
    ASSERT_FALSE(r.done()) << "step " << t;
  }
  const auto last = e->step(zero);
  EXPECT_TRUE(last.truncated);
  EXPECT_FALSE(last.terminated);
  EXPECT_EQ(e->elapsed_steps(), 1000);
  EXPECT_THROW(e->step(zero), Error);
}

TEST(Env, ResetIsDeterministicPerSeedWithTheStatedNoise) {
  for (const char* name : {"halfcheetah", "hopper", "walker2d"}) {
    auto a = make_env(name), b = make_env(name);
    EXPECT_EQ(a->reset(5), b->reset(5)) << name;
    std::vector<double> act(a->spec().act_dim, 0.3);
    for (int t = 0; t < 20; ++t) {
      const auto ra = a->step(act), rb = b->step(act);
      ASSERT_EQ(ra.observation, rb.observation) << name;
      if (ra.done()) break;
    }
    EXPECT_NE(a->reset(5), a->reset(6)) << name;
    // Noise bounds: U(±0.1) on qpos for the cheetah, U(±0.005) on both for hopper and walker.
    const double bound = std::string(name) == "halfcheetah" ? 0.1 : 0.005;
    const mjModel* m = a->model();
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
      a->reset(seed);
      const auto s = a->state();
      for (int i = 0; i < m->nq; ++i) EXPECT_LE(std::abs(s.qpos[i] - m->qpos0[i]), bound);
      if (bound < 0.1) {
        for (double v : s.qvel) EXPECT_LE(std::abs(v), bound);
      }
    }
  }
}

TEST(Env, AResetAfterAnyHistoryStartsTheEpisodeOfAFreshEnvAndOfMujocosFullReset) {
  // reset() clears only what a step reads, not all of mjData (environment.cpp): after episodes
  // of falls and contacts, and a rejected unstable state, the next episode must be bit for bit
  // the one a fresh env starts and the one after MuJoCo's own mj_resetData.
  for (const char* name : {"halfcheetah", "hopper", "walker2d"}) {
    auto used = make_env(name), fresh = make_env(name), full = make_env(name);
    const int A = used->spec().act_dim;
    Rng rng(11, "history");
    std::vector<double> act(A);
    for (auto* e : {used.get(), full.get()}) {
      e->reset(1);
      auto s = e->state();
      s.qvel[0] = 1e300;  // an unstable step leaves MuJoCo's warning counters set
      e->set_state(s);
      EXPECT_TRUE(e->step(act).unstable) << name;
      e->reset(2);
      for (int t = 0; t < 3000; ++t) {
        for (auto& x : act) x = rng.uniform(-1, 1);
        if (e->step(act).done()) e->reset(static_cast<std::uint64_t>(t));
      }
    }
    mj_resetData(full->model(), full->data());
    const auto first = used->reset(42);
    EXPECT_EQ(used->data()->warning[mjWARN_BADQVEL].number, 0) << name;
    ASSERT_EQ(first, fresh->reset(42)) << name;
    ASSERT_EQ(first, full->reset(42)) << name;
    Rng actions(12, "episode");
    for (int t = 0; t < 1000; ++t) {
      for (auto& x : act) x = actions.uniform(-1, 1);
      const auto a = used->step(act), b = fresh->step(act), c = full->step(act);
      ASSERT_EQ(a.observation, b.observation) << name << " step " << t;
      ASSERT_EQ(a.observation, c.observation) << name << " step " << t;
      ASSERT_EQ(a.reward, b.reward);
      ASSERT_EQ(a.reward, c.reward);
      ASSERT_EQ(a.terminated, b.terminated);
      ASSERT_FALSE(a.unstable);
      if (a.done()) break;
    }
  }
}

// Pre-2.1.1 masses, centres of mass and inertias (docs/environments.md#capsule-masses-and-inertias).
struct BodyInertial {
  const char* body;
  double mass, com_x, com_z, ixx, iyy, izz, ixz;
};

void expect_inertials(const char* env_name, const std::vector<BodyInertial>& table) {
  auto e = make_env(env_name);
  const mjModel* m = e->model();
  for (const auto& row : table) {
    const int b = mj_name2id(m, mjOBJ_BODY, row.body);
    ASSERT_GE(b, 0) << row.body;
    EXPECT_NEAR(m->body_mass[b], row.mass, 1e-8 * row.mass) << env_name << "." << row.body;
    EXPECT_NEAR(m->body_ipos[3 * b + 0], row.com_x, 1e-6) << row.body;
    EXPECT_NEAR(m->body_ipos[3 * b + 1], 0.0, 1e-12) << row.body;
    EXPECT_NEAR(m->body_ipos[3 * b + 2], row.com_z, 1e-6) << row.body;
    // Full tensor in body axes: R · diag(body_inertia) · Rᵀ with R from body_iquat.
    double R[9];
    mju_quat2Mat(R, m->body_iquat + 4 * b);
    double I[3][3] = {};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) I[i][j] += R[3 * i + k] * m->body_inertia[3 * b + k] * R[3 * j + k];
    const double tol = 2e-6 * std::max(row.ixx, std::max(row.iyy, row.izz));  // table has 6 significant digits
    EXPECT_NEAR(I[0][0], row.ixx, tol) << row.body;
    EXPECT_NEAR(I[1][1], row.iyy, tol) << row.body;
    EXPECT_NEAR(I[2][2], row.izz, tol) << row.body;
    EXPECT_NEAR(I[0][2], row.ixz, tol) << row.body;
    EXPECT_NEAR(I[0][1], 0.0, tol) << row.body;
    EXPECT_NEAR(I[1][2], 0.0, tol) << row.body;
  }
}

TEST(Env, MassesAndInertiasAreThePre211Values) {
  expect_inertials("halfcheetah", {
      {"torso", 6.36031332, 0.149138, 0.024856, 0.0248192, 0.894454, 0.876364, -0.0786398},
      {"bthigh", 1.53524804, 0.1, -0.13, 0.0101525, 0.0152558, 0.00672751, 0.00659708},
      {"bshin", 1.58093995, -0.14, -0.07, 0.00460685, 0.0166083, 0.0136741, -0.00593421},
      {"bfoot", 1.06919060, 0.03, -0.097, 0.00513746, 0.00544432, 0.00143806, 0.00110876},
      {"fthigh", 1.42558747, -0.07, -0.12, 0.00964957, 0.0123185, 0.00417721, -0.00466139},
      {"fshin", 1.17885117, 0.065, -0.09, 0.00527672, 0.0071627, 0.0031332, 0.00275673},
      {"ffoot", 0.84986945, 0.045, -0.07, 0.00226192, 0.00289975, 0.00153699, 0.000932315},
  });
  const std::vector<BodyInertial> legs = {
      {"torso", 3.53429174, 0, 0, 0.0618501, 0.0618501, 0.00441786, 0},
      {"thigh", 3.92699082, 0, -0.225, 0.0842667, 0.0842667, 0.00490874, 0},
      {"leg", 2.71433605, 0, 0, 0.0670441, 0.0670441, 0.00217147, 0},
  };
  auto hopper = legs;
  hopper.push_back({"foot", 5.08938010, -0.065, 0.1, 0.00916088, 0.0904637, 0.0904637, 0});
  expect_inertials("hopper", hopper);
  auto walker = legs;
  walker.push_back({"foot", 2.94053072, -0.1, 0.1, 0.00529296, 0.0192115, 0.0192115, 0});
  walker.push_back({"thigh_left", 3.92699082, 0, -0.225, 0.0842667, 0.0842667, 0.00490874, 0});
  walker.push_back({"leg_left", 2.71433605, 0, 0, 0.0670441, 0.0670441, 0.00217147, 0});
  walker.push_back({"foot_left", 2.94053072, -0.1, 0.1, 0.00529296, 0.0192115, 0.0192115, 0});
  expect_inertials("walker2d", walker);
}

// Compiles an MJCF string with this MuJoCo; returns the error text ("" on success).
std::string compile_error(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "m.xml", int(xml.size()));
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "m.xml")], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML("m.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m) mj_deleteModel(m);
  return m ? "" : (error[0] ? error : "unknown error");
}

TEST(Env, ModelsLoadWithTheStrictParserWhichRejectsTheOriginalFootPosition) {
  EXPECT_EQ(mj_version(), 222) << "the models and their masses are written for MuJoCo 2.2.2";
  for (const char* xml : {env::models::half_cheetah_xml, env::models::hopper_xml, env::models::walker2d_xml})
    EXPECT_EQ(compile_error(xml), "");
  // The original gym hopper's foot position string, which old MuJoCo parsed leniently.
  std::string original = env::models::hopper_xml;
  const std::string ours = "<body name=\"foot\" pos=\"0.13 0 0\">";
  const auto at = original.find(ours);
  ASSERT_NE(at, std::string::npos);
  original.replace(at, ours.size(), "<body name=\"foot\" pos=\"0.13/2 0 0.1\">");
  EXPECT_NE(compile_error(original), "");
}

TEST(Env, BadActionsAreClearErrors) {
  auto e = make_env("hopper");
  e->reset(0);
  auto msg = [&](std::vector<double> a) {
    try {
      e->step(a);
    } catch (const Error& err) {
      return std::string(err.what());
    }
    return std::string();
  };
  EXPECT_NE(msg({0.1, 0.2}).find("action has 2 values, expected 3"), std::string::npos);
  EXPECT_NE(msg({0.1, std::nan(""), 0.0}).find("action[1] (leg) is not finite"), std::string::npos);
  EXPECT_NE(msg({std::numeric_limits<double>::infinity(), 0, 0}).find("action[0]"), std::string::npos);
  EXPECT_NO_THROW(e->step(std::vector<double>{0.1, 0.2, 0.3}));  // the episode is still usable
}

TEST(Env, UnstableSimulationEndsTheEpisodeWithAFlag) {
  auto e = make_env("halfcheetah");
  e->reset(0);
  auto s = e->state();
  s.qvel[3] = 1e300;  // MuJoCo rejects this state (bad qacc/qvel) instead of integrating it
  e->set_state(s);
  const auto r = e->step(std::vector<double>(6, 0.0));
  EXPECT_TRUE(r.unstable);
  EXPECT_TRUE(r.done());
  EXPECT_THROW(e->step(std::vector<double>(6, 0.0)), Error);
  EXPECT_NO_THROW(e->reset(1));  // a fresh episode works
  EXPECT_FALSE(e->step(std::vector<double>(6, 0.0)).unstable);
}

TEST(Env, NormalizedScoreUsesD4rlConstants) {
  const auto s = env::env_spec("walker2d");
  EXPECT_DOUBLE_EQ(env::normalized_score(s, 1.629008), 0.0);
  EXPECT_DOUBLE_EQ(env::normalized_score(s, 4592.3), 100.0);
  EXPECT_NEAR(env::normalized_score(env::env_spec("hopper"), 1607.0), 100 * (1607 + 20.272305) / (3234.3 + 20.272305),
              1e-12);
  EXPECT_DOUBLE_EQ(env::env_spec("halfcheetah").ref_min_score, -280.178953);
  EXPECT_DOUBLE_EQ(env::env_spec("halfcheetah").ref_max_score, 12135.0);
}

TEST(Env, ParallelEvaluationDependsOnlyOnTheSeed) {
  const auto one = env::evaluate("hopper", env::random_policy(), 7, 3, 1);
  const auto three = env::evaluate("hopper", env::random_policy(), 7, 3, 3);
  ASSERT_EQ(one.episodes.size(), 7u);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(one.episodes[j].episode_return, three.episodes[j].episode_return) << j;
    EXPECT_EQ(one.episodes[j].length, three.episodes[j].length) << j;
  }
  EXPECT_EQ(one.mean_normalized_score, three.mean_normalized_score);
  const auto other = env::evaluate("hopper", env::random_policy(), 7, 4, 3);
  EXPECT_NE(one.mean_return, other.mean_return);
  // The mean of the per-episode normalised scores is the normalised mean return.
  EXPECT_NEAR(one.mean_normalized_score, env::normalized_score(env::env_spec("hopper"), one.mean_return), 1e-9);
}

}  // namespace
}  // namespace edac
