#pragma once
// What shapes the simulated humanoid (humanoid.hpp), without MuJoCo: HumanoidConfig, the
// joints' hinge orders and limits, the contact exclusions, the segment masses and the
// collision volumes (defined in humanoid_spec.cpp and humanoid.cpp). A ScoreConfig holds a
// HumanoidConfig, so code that configures scoring needs no MuJoCo header.

#include <array>
#include <utility>
#include <vector>

#include "core/motion/skeleton.hpp"
#include "core/physics/hinges.hpp"

namespace dancerl::physics {

enum class JointGroup : int {
  kHip,
  kKnee,
  kAnkle,
  kToe,
  kSpine,
  kNeck,
  kHead,
  kCollar,
  kShoulder,
  kElbow,
  kWrist,
  kHand
};
inline constexpr int kNumJointGroups = 12;

struct Gains {
  double kp = 0;  // N m / rad
  double kd = 0;  // N m s / rad, the joint's (implicit) damping
};

// Everything that shapes the model, with the defaults used for scoring.
struct HumanoidConfig {
  double timestep_s = 1.0 / 240.0;  // 240 Hz clearly better than 120, 480 no better
  // Total body mass; 0 means 22.5 kg/m^2 (a mid-range adult BMI) times height^2, 65 kg at 1.70 m.
  double body_mass_kg = 0.0;
  double floor_friction = 1.0;  // sliding friction of floor and body (MuJoCo's default 1)
  // PD gains per JointGroup, PHC's: hips, knees, ankles 800/80; feet (toes)
  // 500/50; spine 1000/100; neck, head, collars, shoulders, elbows 500/50; wrists, hands 300/30.
  std::array<Gains, kNumJointGroups> gains = {{{800, 80},
                                               {800, 80},
                                               {800, 80},
                                               {500, 50},
                                               {1000, 100},
                                               {500, 50},
                                               {500, 50},
                                               {500, 50},
                                               {500, 50},
                                               {500, 50},
                                               {300, 30},
                                               {300, 30}}};
  // Motor torque limits per JointGroup (N m) for a 65 kg, 1.70 m body; scaled by
  // mass x height for other bodies. Of the order of human peak joint torques (hip and knee
  // ~300, ankle ~200, shoulder ~150, elbow ~100): generous, since tight limits measurably
  // fail plausible dances, but bounded, so that a reference cannot be tracked by any force.
  std::array<double, kNumJointGroups> torque_limit_nm = {300, 300, 200, 80,  300, 120,
                                                         80,  120, 150, 100, 50,  30};
  // Added rotor inertia per hinge (kg m^2). Needed: the three hinges of a joint share one body,
  // so at gimbal lock (middle hinge at +-90 deg) the mass matrix loses rank and MuJoCo
  // reports huge accelerations (with 0, 105 clean 5 s corpus windows went unstable).
  double armature = 0.01;

  // ---- Experiment-only switches, from here to the end of the struct. Their defaults are
  // what scoring and fine-tuning use; the other values exist for the studies in
  // experiments/imitation-physics/ (bench/physics_bench's DANCERL_ARMDAMP, DANCERL_SOLVER,
  // DANCERL_ITER, DANCERL_NOSELF and DANCERL_MARGIN; `dancerl score --self-contact-margin`)
  // and for tests, never for a run whose rewards are compared with the documented ones. ----

  // The PD's damping made implicit through the inertia instead of MuJoCo's joint damping: no
  // joint damping, armature + timestep x kd per hinge, the controller applying -kd qdot
  // itself. Off contact it is the same Euler step ((M + h kd) qacc = f - kd qdot); MuJoCo's
  // implicit damping factorizes M + h kd a second time every step, after solving the
  // constraints for M alone. Measured (experiments/imitation-physics/): 0.91 of the time,
  // corpus clean r_imit 0.831 vs 0.808, 89 vs 125 falls of 637, AUC 0.616 vs 0.549. Off by
  // default: it would change every reward the fine-tuning tables rest on.
  bool damping_as_armature = false;
  // MuJoCo's constraint solver. Newton (50 iterations; it converges in a few) is the
  // default. PGS with 10 iterations scores a 5 s clip in 0.76 of the time and tracks the
  // corpus as well (physics_bench corpus, stride 75: clean r_imit 0.814 vs 0.808, 103 vs 125
  // falls of 637, AUC 0.550 vs 0.549) but holds a standing body less exactly (largest body
  // distance 12.6 mm against 0.95 mm, residual 0.067 vs 0.022 body weights; 4-13 mm at
  // 15-30 iterations): experiments/imitation-physics/.
  enum class Solver { kNewton, kPgs };
  Solver solver = Solver::kNewton;
  int solver_iterations = 50;
  // Collisions between body parts (off: only the floor; for experiments, never for scoring).
  bool self_collision = true;
  // For experiments only: > 0 makes body parts meet at this distance (m) instead of at
  // their surfaces, as explicit contact pairs with this margin (the floor keeps none), so
  // the humanoid keeps a limb that far from a part it would touch and the imitation reward
  // sees near-penetration as well. 0 (the default): parts meet at their surfaces.
  double self_contact_margin_m = 0.0;
};

// A joint's three hinges: axis order and ranges (radians, in that order), its group.
struct JointSpec {
  JointGroup group = JointGroup::kSpine;
  HingeAxes axes = {0, 1, 2};
  std::array<std::pair<double, double>, 3> range_rad{};
};

// The spec of SMPL joint j (1..23); right-side joints mirror the left ones.
JointSpec joint_spec(int joint);

// Body pairs (SMPL joint indices) excluded from collision beyond parent-child: PHC's
// (docs/physics.md) and ours, each explained in humanoid_spec.cpp.
std::vector<std::pair<int, int>> excluded_body_pairs();

// Segment mass fractions of total body mass per SMPL body (sum 1), de Leva (1996).
std::array<double, motion::kNumJoints> segment_mass_fractions();

// One collision volume (the humanoid has exactly one per body), in its body's frame: relative
// to the joint, axes as the world's in the rest pose. The penetration metric can triangulate
// these; the MJCF is written from them.
struct PartGeom {
  enum class Shape { kCapsule, kBox, kSphere };
  int joint = 0;  // SMPL joint = body
  Shape shape = Shape::kCapsule;
  Vec3 from = Vec3::Zero(), to = Vec3::Zero();  // capsule axis end points, m
  Vec3 centre = Vec3::Zero();                   // box and sphere centre, m
  Vec3 half_size = Vec3::Zero();                // box half extents, m
  double radius_m = 0;                          // capsule and sphere radius
};

// The 24 collision volumes, index = SMPL joint, sized from the skeleton's proportions
// (fractions of height in humanoid_spec.cpp).
std::vector<PartGeom> part_geoms(const motion::Skeleton& skeleton);

}  // namespace dancerl::physics
