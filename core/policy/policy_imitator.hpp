#pragma once
// The learned imitation policy behind the Imitator interface: the humanoid tracks a
// reference from its first frame with the policy's mean action at every control step (one
// per reference frame), as the paper scores a motion with its imitation policy. What it
// returns is the environment's record (TrackingEnv::imitation): the imitated motion, the
// residual wrench, body distance, self-contact force and the first failed frame; the
// simulation runs on after a fall, as the tracking controller's does.
//
// The header names no MuJoCo type (the environments live in policy_imitator.cpp), so code
// that scores through a learned imitator needs no MuJoCo header, as with the tracker.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/common/error.hpp"
#include "core/control/policy_file.hpp"
#include "core/physics/imitator.hpp"
#include "core/physics/tracking_env_config.hpp"

namespace dancerl::physics {
class Humanoid;  // humanoid.hpp (MuJoCo's model)
}  // namespace dancerl::physics

namespace dancerl::policy {

// How the policy acts when it scores, if not as it was trained (experiments: the physics
// rate, the residual bounds, self-collision; bench/physics_bench's DANCERL_P* knobs).
struct PolicyActing {
  // Applied to the environment the layout names, after the layout check: the policy then acts
  // in the changed environment (its observation and action sizes stay; rates and bounds may
  // change).
  std::function<void(physics::TrackingEnvConfig&)> adjust;
  bool sample = false;  // a draw from pi(. | s) at every step instead of the mean action
  uint64_t seed = 1;    // the draws' stream (the same for every clip: scores are repeatable)
};

class PolicyImitator final : public physics::Imitator {
 public:
  // Checks that the model's observation layout is the environment's; `source` names the
  // model (its file) in errors.
  static Result<std::unique_ptr<PolicyImitator>> create(control::PolicyModel model,
                                                        const motion::Skeleton& skeleton,
                                                        const physics::TrackingEnvConfig& config,
                                                        const std::string& source,
                                                        const PolicyActing& acting = {});
  // The same from a policy file (control::load_policy_model), in the environment its
  // observation layout names (physics::env_config_from_layout over `base`).
  static Result<std::unique_ptr<PolicyImitator>> load(const std::string& path,
                                                      const motion::Skeleton& skeleton,
                                                      const physics::TrackingEnvConfig& base = {},
                                                      const PolicyActing& acting = {});

  ~PolicyImitator() override;

  // Needs a reference of at least 2 frames at the rate the policy acts (one control step a
  // frame); safe to call from several threads at once (an environment per caller).
  Result<physics::Imitation> imitate(const motion::Motion& reference) const override;

  const physics::Humanoid& humanoid() const { return *humanoid_; }
  const control::PolicyModel& model() const;
  const physics::TrackingEnvConfig& config() const { return config_; }  // the one it acts in

 private:
  struct State;  // the acting policy and the pool of environments (policy_imitator.cpp)

  PolicyImitator(std::shared_ptr<const physics::Humanoid> humanoid, control::PolicyModel model,
                 const physics::TrackingEnvConfig& config, const PolicyActing& acting);

  std::shared_ptr<const physics::Humanoid> humanoid_;
  physics::TrackingEnvConfig config_;
  bool sample_ = false;
  uint64_t seed_ = 1;
  std::unique_ptr<State> state_;
};

}  // namespace dancerl::policy
