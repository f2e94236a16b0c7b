#include "core/physics/humanoid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "core/motion/fk.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

const Humanoid& humanoid() {
  static const std::shared_ptr<const Humanoid> h = [] {
    auto built = make_humanoid(make_skeleton(1.70));
    EXPECT_TRUE(built.has_value()) << built.error().message;
    return *built;
  }();
  return *h;
}

// Puts frame `f` of a motion into qpos (hinge angles by hinges.hpp's decomposition).
void set_pose(const Humanoid& h, const Motion& m, int f, mjData* d) {
  const JointAddress& root = h.joint(kPelvis);
  for (int c = 0; c < 3; ++c) d->qpos[root.qpos + c] = m.root_position(f, c);
  const Quat q = axis_angle_to_quat(m.rotation(f, kPelvis));
  d->qpos[root.qpos + 3] = q.w();
  d->qpos[root.qpos + 4] = q.x();
  d->qpos[root.qpos + 5] = q.y();
  d->qpos[root.qpos + 6] = q.z();
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    const Vec3 angles = hinge_angles(a.spec.axes, axis_angle_to_matrix(m.rotation(f, j)));
    for (int i = 0; i < 3; ++i) d->qpos[a.qpos + i] = angles[i];
  }
}

TEST(Humanoid, HasOneBodyPerJointThreeHingesAndAMotorEach) {
  const mjModel* m = humanoid().model();
  EXPECT_EQ(m->nbody, 1 + kNumJoints);
  EXPECT_EQ(m->ngeom, 1 + kNumJoints);  // the floor and one volume per body
  EXPECT_EQ(m->njnt, 1 + 3 * (kNumJoints - 1));
  EXPECT_EQ(m->nq, 7 + 69);
  EXPECT_EQ(m->nv, 6 + 69);
  EXPECT_EQ(m->nu, 69);
  EXPECT_EQ(m->jnt_type[0], mjJNT_FREE);
  for (int j = 1; j < m->njnt; ++j) {
    EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE);
    EXPECT_TRUE(m->jnt_limited[j]);
  }
  EXPECT_EQ(m->opt.integrator, mjINT_EULER);  // implicit joint damping
  EXPECT_NEAR(m->opt.timestep, 1.0 / 240.0, 1e-14);
}

TEST(Humanoid, BodyAndGeomMapsRoundTrip) {
  const Humanoid& h = humanoid();
  for (int j = 0; j < kNumJoints; ++j) {
    const int body = h.joint(j).body;
    EXPECT_EQ(h.joint_of_body(body), j);
    EXPECT_STREQ(mj_id2name(h.model(), mjOBJ_BODY, body), kJointNames[j].data());
    // The parent in MuJoCo is the SMPL parent.
    const int parent = h.model()->body_parentid[body];
    EXPECT_EQ(h.joint_of_body(parent), kParents[j]);
  }
  EXPECT_EQ(h.joint_of_body(0), -1);
  EXPECT_EQ(h.joint_of_geom(h.floor_geom()), -1);
  for (int g = 0; g < h.model()->ngeom; ++g) {
    if (g == h.floor_geom()) continue;
    EXPECT_EQ(h.joint_of_body(h.model()->geom_bodyid[g]), h.joint_of_geom(g));
  }
}

TEST(Humanoid, MassesFollowDeLeva) {
  const auto f = segment_mass_fractions();
  EXPECT_NEAR(std::accumulate(f.begin(), f.end(), 0.0), 1.0, 1e-12);
  const Humanoid& h = humanoid();
  const double total = 22.5 * 1.70 * 1.70;  // 65.025 kg
  EXPECT_NEAR(h.total_mass_kg(), total, 1e-6);
  EXPECT_NEAR(h.body_weight_n(), total * 9.81, 1e-6);
  const mjModel* m = h.model();
  EXPECT_NEAR(m->body_mass[h.joint(kLeftHip).body], 0.1416 * total, 1e-6);    // thigh
  EXPECT_NEAR(m->body_mass[h.joint(kRightKnee).body], 0.0433 * total, 1e-6);  // shank
  EXPECT_NEAR(m->body_mass[h.joint(kPelvis).body], 0.1117 * total, 1e-6);     // lower trunk
  const double hand =
      m->body_mass[h.joint(kLeftWrist).body] + m->body_mass[h.joint(kLeftHand).body];
  EXPECT_NEAR(hand, 0.0061 * total, 1e-6);
}

// Body origins are the FK joint positions for any pose: MuJoCo's kinematics of the hinges
// and our motion representation agree.
TEST(Humanoid, KinematicsMatchForwardKinematicsOfTheMotion) {
  const Humanoid& h = humanoid();
  const Skeleton& skeleton = h.skeleton();
  Motion m = rest_motion(1, skeleton);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 0.6);
  m.root_position.row(0) << 0.3, -0.2, 1.1;
  for (int j = 0; j < kNumJoints; ++j) m.set_rotation(0, j, Vec3(n(rng), n(rng), n(rng)));
  auto d = h.make_data();
  set_pose(h, m, 0, d.get());
  mj_kinematics(h.model(), d.get());
  const Kinematics k = forward_kinematics(m, skeleton);
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 sim(d->xpos + 3 * h.joint(j).body);
    EXPECT_LT((sim - k.position(0, j)).norm(), 1e-9) << kJointNames[j];
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> xmat(d->xmat +
                                                                              9 * h.joint(j).body);
    EXPECT_LT((Mat3(xmat) - k.global_rotation(0, j)).norm(), 1e-9) << kJointNames[j];
  }
}

TEST(Humanoid, SolesRestOnTheFloorInTheRestPose) {
  const Humanoid& h = humanoid();
  auto d = h.make_data();
  mj_kinematics(h.model(), d.get());
  const mjModel* m = h.model();
  for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) {
    const int g = m->body_geomadr[h.joint(j).body];
    ASSERT_EQ(m->geom_type[g], mjGEOM_BOX);
    EXPECT_NEAR(d->geom_xpos[3 * g + 2] - m->geom_size[3 * g + 2], 0.0, 1e-9) << kJointNames[j];
  }
  // Nothing is below the soles: the lowest point of every volume in the rest pose.
  const auto rest = rest_positions(h.skeleton());
  for (const PartGeom& g : part_geoms(h.skeleton())) {
    const double base = rest(g.joint, 2);
    double lowest = 0;
    switch (g.shape) {
      case PartGeom::Shape::kCapsule:
        lowest = base + std::min(g.from.z(), g.to.z()) - g.radius_m;
        break;
      case PartGeom::Shape::kBox:
        lowest = base + g.centre.z() - g.half_size.z();
        break;
      case PartGeom::Shape::kSphere:
        lowest = base + g.centre.z() - g.radius_m;
        break;
    }
    EXPECT_GT(lowest, -1e-9) << kJointNames[g.joint];
  }
}

TEST(Humanoid, RightJointsMirrorTheLeftOnes) {
  for (int j = 1; j < kNumJoints; ++j) {
    const int mirror = kMirror[j];
    const JointSpec a = joint_spec(j), b = joint_spec(mirror);
    EXPECT_EQ(a.axes, b.axes);
    EXPECT_EQ(a.group, b.group);
    for (int i = 0; i < 3; ++i) {
      const auto [lo, hi] = a.range_rad[i];
      const auto [mlo, mhi] = b.range_rad[i];
      if (mirror == j || a.axes[i] == 0) {
        EXPECT_DOUBLE_EQ(lo, mlo);
        EXPECT_DOUBLE_EQ(hi, mhi);
      } else {
        EXPECT_DOUBLE_EQ(lo, -mhi);
        EXPECT_DOUBLE_EQ(hi, -mlo);
      }
      EXPECT_LT(lo, hi);
    }
  }
  // The knee bends one way only: flexion up to 150 degrees, 5 of hyperextension.
  const JointSpec knee = joint_spec(kRightKnee);
  EXPECT_EQ(knee.axes[0], 0);
  EXPECT_NEAR(knee.range_rad[0].first, -5 * M_PI / 180, 1e-12);
  EXPECT_NEAR(knee.range_rad[0].second, 150 * M_PI / 180, 1e-12);
}

TEST(Humanoid, ModelCarriesTheSpecLimitsGainsAndTorques) {
  const Humanoid& h = humanoid();
  const mjModel* m = h.model();
  const HumanoidConfig config;
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    const int group = static_cast<int>(a.spec.group);
    for (int i = 0; i < 3; ++i) {
      const int jnt = m->dof_jntid[a.dof + i];
      const JointSpec spec = joint_spec(j);
      EXPECT_NEAR(m->jnt_range[2 * jnt], spec.range_rad[i].first, 1e-11);
      EXPECT_NEAR(m->jnt_range[2 * jnt + 1], spec.range_rad[i].second, 1e-11);
      EXPECT_EQ(m->jnt_axis[3 * jnt + a.spec.axes[i]], 1.0);
      EXPECT_DOUBLE_EQ(m->dof_damping[a.dof + i], config.gains[group].kd);
      EXPECT_EQ(m->actuator_trnid[2 * (a.actuator + i)], jnt);
      EXPECT_NEAR(m->actuator_ctrlrange[2 * (a.actuator + i) + 1], a.torque_limit_nm, 1e-9);
    }
    EXPECT_DOUBLE_EQ(a.gains.kp, config.gains[group].kp);
  }
  // 65 kg x 1.70 m is the reference body of the torque table: hips at 300 N m.
  EXPECT_NEAR(h.joint(kLeftHip).torque_limit_nm, 300.0 * 65.025 / 65.0, 1e-9);
  EXPECT_DOUBLE_EQ(h.joint(kSpine1).gains.kp, 1000.0);   // PHC's spine
  EXPECT_DOUBLE_EQ(h.joint(kLeftWrist).gains.kd, 30.0);  // PHC's wrists
}

TEST(Humanoid, ScalesWithHeight) {
  auto small = make_humanoid(make_skeleton(1.50));
  ASSERT_TRUE(small.has_value()) << small.error().message;
  EXPECT_NEAR((*small)->total_mass_kg(), 22.5 * 1.5 * 1.5, 1e-6);
  EXPECT_LT((*small)->joint(kLeftKnee).torque_limit_nm,
            humanoid().joint(kLeftKnee).torque_limit_nm);
  HumanoidConfig heavy;
  heavy.body_mass_kg = 90;
  auto big = make_humanoid(make_skeleton(1.70), heavy);
  ASSERT_TRUE(big.has_value());
  EXPECT_NEAR((*big)->total_mass_kg(), 90.0, 1e-6);
}

TEST(Humanoid, RejectsBadConfigurationAndBadXml) {
  EXPECT_FALSE(make_humanoid(make_skeleton(5.0)).has_value());
  HumanoidConfig slow;
  slow.timestep_s = 0.1;
  const auto r = make_humanoid(make_skeleton(1.70), slow);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("timestep"), std::string::npos);
  HumanoidConfig no_iterations;
  no_iterations.solver_iterations = 0;
  const auto n = make_humanoid(make_skeleton(1.70), no_iterations);
  ASSERT_FALSE(n.has_value());
  EXPECT_NE(n.error().message.find("solver iterations"), std::string::npos);
  const auto bad =
      compile_mjcf("<mujoco><worldbody><geom type=\"nonsense\"/></worldbody></mujoco>");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("MJCF"), std::string::npos);
}

TEST(Humanoid, MjcfCompilesOnItsOwn) {
  const std::string xml = humanoid_mjcf(make_skeleton(1.80));
  EXPECT_NE(xml.find("<freejoint"), std::string::npos);
  const auto model = compile_mjcf(xml);
  ASSERT_TRUE(model.has_value()) << model.error().message;
  EXPECT_EQ((*model)->nu, 69);
}

TEST(Humanoid, CarriesTheConfiguredSolver) {
  const auto newton = make_humanoid(make_skeleton(1.70));
  ASSERT_TRUE(newton.has_value());
  EXPECT_EQ((*newton)->model()->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ((*newton)->model()->opt.iterations, 50);
  HumanoidConfig config;
  config.solver = HumanoidConfig::Solver::kPgs;
  config.solver_iterations = 10;
  const auto pgs = make_humanoid(make_skeleton(1.70), config);
  ASSERT_TRUE(pgs.has_value());
  EXPECT_EQ((*pgs)->model()->opt.solver, mjSOL_PGS);
  EXPECT_EQ((*pgs)->model()->opt.iterations, 10);
}

// The option moves the PD's damping from MuJoCo's joint damping into the inertia: no joint
// damping, armature + timestep x kd per hinge. Off contact and limits one Euler step is the
// same as MuJoCo's implicit damping once the model's owner applies -kd qdot itself.
TEST(Humanoid, DampingAsArmatureStepsLikeImplicitDamping) {
  HumanoidConfig config;
  config.damping_as_armature = true;
  const auto built = make_humanoid(make_skeleton(1.70), config);
  ASSERT_TRUE(built.has_value()) << built.error().message;
  const Humanoid& moved = **built;
  const Humanoid& plain = humanoid();
  const mjModel* a = moved.model();
  const mjModel* b = plain.model();
  ASSERT_EQ(a->nv, b->nv);
  for (int j = 1; j < kNumJoints; ++j)
    for (int i = 0; i < 3; ++i) {
      const int dof = moved.joint(j).dof + i;
      EXPECT_EQ(a->dof_damping[dof], 0.0);
      EXPECT_NEAR(a->dof_armature[dof],
                  config.armature + config.timestep_s * moved.joint(j).gains.kd, 1e-12);
      EXPECT_NEAR(b->dof_armature[dof], config.armature, 1e-12);
    }
  // The rest pose 1 m above the floor (no contact, every hinge inside its limits), turning
  // hinges, no motor torque: one step of each.
  DataPtr da = moved.make_data(), db = plain.make_data();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> speed(-2.0, 2.0);
  for (mjData* d : {da.get(), db.get()}) d->qpos[moved.joint(kPelvis).qpos + 2] += 1.0;
  for (int v = 0; v < a->nv; ++v) da->qvel[v] = db->qvel[v] = speed(rng);
  const std::vector<double> before(db->qvel, db->qvel + a->nv);
  for (int v = 0; v < a->nv; ++v) da->qfrc_applied[v] = -b->dof_damping[v] * da->qvel[v];
  mj_step(a, da.get());
  mj_step(b, db.get());
  EXPECT_EQ(da->ncon, 0);
  EXPECT_EQ(db->ncon, 0);
  EXPECT_EQ(da->nefc, 0);
  // The change of velocity (MuJoCo's qacc of the damped model is the one before its implicit
  // damping, so the velocities are what to compare).
  double worst = 0, largest = 0;
  for (int v = 0; v < a->nv; ++v) {
    worst = std::max(worst, std::abs(da->qvel[v] - db->qvel[v]));
    largest = std::max(largest, std::abs(db->qvel[v] - before[v]));
  }
  EXPECT_GT(largest, 0.05);  // rad/s in one step: the damping decelerates every hinge
  EXPECT_LT(worst, 1e-9 * largest) << "largest change " << largest << ", worst difference " << worst;
}

}  // namespace
}  // namespace dancerl::physics
