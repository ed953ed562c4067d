// The public edac::Policy (include/edac/policy.h) over the actor kernels.
#include <edac/policy.h>

#include <cmath>
#include <mutex>

#include "core/error.h"
#include "nn/actor.h"
#include "policy/actor_file.h"

namespace edac {

struct Policy::Impl {
  nn::TanhGaussianActor<float> actor;
  // act() is const and callable from several threads: they take turns on the one workspace.
  mutable std::mutex ws_lock;
  mutable nn::ActorWorkspace<float> ws;
  std::map<std::string, std::string> metadata;
  Impl(nn::TanhGaussianActor<float> a, std::map<std::string, std::string> m)
      : actor(std::move(a)), ws(actor, 1), metadata(std::move(m)) {}
  Impl(const Impl& o) : actor(o.actor), ws(actor, 1), metadata(o.metadata) {}
};

namespace {
// A moved-from Policy holds nothing; using it is an error, not a null dereference.
template <class ImplPtr>
auto& live(const ImplPtr& impl) {
  if (!impl) throw Error("policy: this edac::Policy was moved from; assign a loaded one to it first");
  return *impl;
}
}  // namespace

Policy::Policy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Policy::Policy(const Policy& other) : impl_(std::make_unique<Impl>(live(other.impl_))) {}
Policy& Policy::operator=(const Policy& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(live(other.impl_));
  return *this;
}
Policy::Policy(Policy&&) noexcept = default;
Policy& Policy::operator=(Policy&&) noexcept = default;
Policy::~Policy() = default;

Policy Policy::load(const std::string& path) {
  std::map<std::string, std::string> metadata;
  auto actor = policy::load_actor(path, &metadata);
  return Policy(std::make_unique<Impl>(std::move(actor), std::move(metadata)));
}

int Policy::observation_dim() const { return live(impl_).actor.obs_dim; }
int Policy::action_dim() const { return live(impl_).actor.act_dim; }
const std::map<std::string, std::string>& Policy::metadata() const { return live(impl_).metadata; }

void Policy::act(std::span<const float> observation, std::span<float> action) const {
  if (static_cast<int>(observation.size()) != observation_dim())
    throw Error("policy: observation has " + std::to_string(observation.size()) + " values, expected " +
                std::to_string(observation_dim()));
  if (static_cast<int>(action.size()) != action_dim())
    throw Error("policy: action buffer has " + std::to_string(action.size()) + " values, expected " +
                std::to_string(action_dim()));
  for (std::size_t i = 0; i < observation.size(); ++i)
    if (!std::isfinite(observation[i])) throw Error("policy: observation[" + std::to_string(i) + "] is not finite");
  const Impl& impl = live(impl_);
  const std::lock_guard<std::mutex> turn(impl.ws_lock);
  nn::actor_deterministic(impl.actor, 1, observation.data(), impl.ws, action.data());
}

std::vector<float> Policy::act(std::span<const float> observation) const {
  std::vector<float> action(action_dim());
  act(observation, action);
  return action;
}

}  // namespace edac
