#pragma once
// Small fixtures for the policy tests: two short reference clips, tiny networks, and an
// environment on the shared humanoid.

#include <memory>

#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "core/policy/trainer.hpp"
#include "tests/physics/test_motions.hpp"

namespace dancerl::policy::testing {

inline ReferenceSet small_references() {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  ReferenceSet r;
  r.ids = {"stand", "squat"};
  r.clips = {physics::testing::standing(40, skeleton), physics::testing::squat_dance(skeleton, 60)};
  return r;
}

inline physics::TrackingEnvConfig env_config() {
  physics::TrackingEnvConfig c;
  c.root_pd = true;
  return c;
}

inline std::shared_ptr<const physics::Humanoid> env_humanoid() {
  static const auto humanoid =
      *physics::make_env_humanoid(motion::make_skeleton(1.70), env_config());
  return humanoid;
}

inline NetworkConfig tiny_networks() {
  return NetworkConfig{.policy_hidden = {16}, .value_hidden = {16}, .disc_hidden = {8},
                       .log_std = -2.0};
}

inline control::TrainingState tiny_state(const Matrix<float>& real, uint64_t seed = 7) {
  auto env = physics::TrackingEnv::create(env_humanoid(), env_config());
  return *initial_state(tiny_networks(), env->observation_size(), env->action_size(),
                        env->amp_feature_size(), env->observation_layout(), real, seed);
}

}  // namespace dancerl::policy::testing
