#pragma once
// The tracking environment's configuration (TrackingEnv, tracking_env.hpp), its observation
// and action sizes and the layout string a policy file records, without MuJoCo: what a
// learned imitator (policy::PolicyImitator) is made with.

#include <string>

#include "core/common/error.hpp"
#include "core/physics/humanoid_spec.hpp"
#include "core/physics/rewards.hpp"

namespace dancerl::physics {

struct TrackingEnvConfig {
  // Physics rate (Hz): MuJoCo's timestep is 1 / physics_hz (make_env_humanoid sets it).
  // 120 by measurement (bench/env_bench.cpp): see core/physics/README.md.
  double physics_hz = 120;
  HumanoidConfig humanoid;             // self-collision on, as in scoring; timestep_s is overridden
  double residual_force_max_bw = 0.2;  // F_max / body weight (ImitatorConfig)
  double residual_torque_max_bw_h = 0.2;  // T_max / (body weight x height) (ImitatorConfig)
  double hinge_action_scale_rad = 1.0;    // hinge offset per unit of action
  // The pelvis wrench as residual force control on top of the tracker's root PD (Yuan and
  // Kitani's RFC with a PD prior): every physics step the wrench is the PD towards the
  // reference's pelvis (ImitatorConfig's gains: 5000 N/m, 500 N s/m; 1000 N m/rad,
  // 100 N m s/rad) plus the policy's residual, the sum clipped to F_max / T_max, so the
  // bound is the same and action 0 is the PD tracker; off, the wrench is the policy's alone.
  // The policy then learns corrections to a tracker that already stands, which a 2-core
  // budget can train, instead of balance from nothing.
  bool root_pd = false;
  double root_kp_n_per_m = 5000;
  double root_kd_ns_per_m = 500;
  double root_kp_nm_per_rad = 1000;
  double root_kd_nms_per_rad = 100;
  double fall_distance_m = 0.25;     // PHC: mean body distance to the reference > 0.25 m
  int future_frames = 2;             // reference frames in the observation, >= 1
  bool gravity_compensation = true;  // as ImitatorConfig
  bool limit_net_torque = true;      // as ImitatorConfig
  RewardConfig reward;               // eq. 5 and eq. 1
};

inline constexpr int kEnvSelfSize = 499;       // the body's own part of the observation
inline constexpr int kEnvFutureSize = 429;     // per future reference frame
inline constexpr int kEnvActionSize = 69 + 6;  // hinge offsets, residual force and torque

// The observation's size for `config`: the body's part and future_frames reference frames.
inline int observation_size_of(const TrackingEnvConfig& config) {
  return kEnvSelfSize + kEnvFutureSize * config.future_frames;
}

// The configuration an observation layout string (TrackingEnv::observation_layout) was
// made with: its rates, action scales, bounds and root_pd, over `base` (the rest: rewards,
// humanoid). Fails on a string that is not a tracking layout of this build.
Result<TrackingEnvConfig> env_config_from_layout(const std::string& layout,
                                                 const TrackingEnvConfig& base = {});

// The observation layout string of an environment of `config` (TrackingEnv::observation_layout):
// every field of the config that the observation, the action and the dynamics depend on.
std::string observation_layout_of(const TrackingEnvConfig& config);

// `config` as its layout string records it (numbers to 6 significant digits): what a resumed
// run, an actor and a scorer rebuild from the layout, so a new run starts with the same.
TrackingEnvConfig as_recorded(const TrackingEnvConfig& config);

// Whether two tracking layouts differ in their dynamics alone (the physics rate, the residual
// wrench's bounds) and in nothing else: the same observation and action (sizes, future
// frames, hinge action scale, root_pd). A policy trained with one can start a run with the
// other (`policy train --init --physics-hz --residual-force-max`).
bool layouts_differ_in_dynamics_only(const std::string& a, const std::string& b);

}  // namespace dancerl::physics
