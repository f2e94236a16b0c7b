#pragma once
// The simulated humanoid: an MJCF model built from the SMPL-24 skeleton, compiled once into a
// read-only mjModel that every thread shares (each thread owns its mjData).
//
// Bodies: one per SMPL joint, nested as kParents, each with its origin at its joint and, at
// zero joint angles, axes aligned with the world (the skeleton's rest pose is a T-pose with
// every local rotation the identity). So a body's rotation relative to its parent is exactly
// the SMPL local rotation, and the body origins are the forward-kinematics joint positions.
// Body j carries the geometry from joint j to its child (kLeftHip is the thigh, kLeftKnee the
// shank, kLeftAnkle the foot, kLeftFoot the toes, kLeftWrist the palm, kLeftHand the fingers).
//
// Joints: the pelvis has a free joint; every other joint three hinges with per-axis human
// limits (hinges rather than a ball joint because a ball joint can only have a cone limit: a
// knee could bend sideways or backwards as far as forwards). The hinge order puts the axis
// of narrowest range, or a limb's twist, in the middle, away from gimbal lock (hinges.hpp).
// Each hinge has a motor with a torque limit per joint group, and kd as the joint's damping,
// which MuJoCo's Euler integrator applies implicitly (docs/physics.md: explicit damping chatters);
// or, with HumanoidConfig::damping_as_armature, h kd in the hinge's armature instead.
//
// Contacts: every pair of body parts collides except parent-child (MuJoCo's parent filter,
// on by default, removes those unless the parent is the world) and the <exclude> pairs of
// excluded_body_pairs(); every part collides with the floor.

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/skeleton.hpp"
#include "core/physics/hinges.hpp"
#include "core/physics/humanoid_spec.hpp"

namespace dancerl::physics {

// The MJCF document of the humanoid of this skeleton.
std::string humanoid_mjcf(const motion::Skeleton& skeleton, const HumanoidConfig& config = {});

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Where a SMPL joint lives in the model.
struct JointAddress {
  int body = -1;      // MuJoCo body id
  int qpos = -1;      // first qpos of its hinges (3 consecutive), or of the free joint
  int dof = -1;       // first dof (3 consecutive; 6 for the free joint)
  int actuator = -1;  // first of its 3 motors (-1 for the pelvis)
  JointSpec spec;
  Gains gains;
  double torque_limit_nm = 0;  // per hinge
};

// The compiled humanoid: immutable after make_humanoid, safe to share between threads.
class Humanoid {
 public:
  const mjModel* model() const { return model_.get(); }
  const motion::Skeleton& skeleton() const { return skeleton_; }
  const HumanoidConfig& config() const { return config_; }
  const std::string& mjcf() const { return mjcf_; }
  const JointAddress& joint(int smpl_joint) const { return joints_[smpl_joint]; }
  // SMPL joint of a MuJoCo body / geom, -1 for the world and the floor.
  int joint_of_body(int body) const { return joint_of_body_[body]; }
  int joint_of_geom(int geom) const;
  int floor_geom() const { return floor_geom_; }
  double total_mass_kg() const { return total_mass_kg_; }
  double body_weight_n() const;  // total mass times |gravity|

  // A new mjData for this model (one per thread), in the rest pose.
  DataPtr make_data() const { return DataPtr(mj_makeData(model_.get())); }

 private:
  friend Result<std::shared_ptr<const Humanoid>> make_humanoid(const motion::Skeleton&,
                                                               const HumanoidConfig&);
  std::unique_ptr<mjModel, ModelDeleter> model_;
  motion::Skeleton skeleton_;
  HumanoidConfig config_;
  std::string mjcf_;
  std::array<JointAddress, motion::kNumJoints> joints_{};
  std::vector<int> joint_of_body_;
  int floor_geom_ = -1;
  double total_mass_kg_ = 0;
};

// Builds the MJCF and compiles it; fails with MuJoCo's message if it does not compile.
Result<std::shared_ptr<const Humanoid>> make_humanoid(const motion::Skeleton& skeleton,
                                                      const HumanoidConfig& config = {});

// Compiles an MJCF document held in memory (through MuJoCo's virtual file system).
Result<std::unique_ptr<mjModel, ModelDeleter>> compile_mjcf(const std::string& xml);

}  // namespace dancerl::physics
