// The humanoid's tables: joint limits and hinge orders, contact exclusions, segment masses
// and collision volumes. Frame (skeleton.hpp): x = the body's left, y = backwards (the body
// faces -y), z = up; every angle below is a rotation of the child relative to its parent
// about that rest-pose axis, for the left side (the right side mirrors it).
#include <cmath>
#include <numbers>

#include "core/physics/humanoid.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;  // joint names
constexpr int X = 0, Y = 1, Z = 2;

struct Limits {
  JointGroup group;
  HingeAxes axes;
  std::array<std::pair<double, double>, 3> range_deg;  // per hinge, in the order of axes
};

// Human ranges of motion, of the order of the AAOS normal values (American Academy of
// Orthopaedic Surgeons, "Joint Motion: Method of Measuring and Recording", 1965), widened where three Euler angles must jointly cover an anatomical cone: for the hips and
// shoulders each box was chosen to contain the Euler angles of every arm / leg direction of
// the anatomical range with +-45..60 degrees of twist (sampled numerically), so they stop
// only the impossible (an arm through the torso is stopped by contacts, not limits).
// Signs for the left side: hip flexion (leg forward) is -x, abduction -y; knee flexion +x;
// ankle plantar flexion +x; toe extension -x; spine / neck flexion (forward) +x; shoulder
// and collar elevation -y, horizontal flexion (forward) -z; elbow flexion -z; wrist and
// finger flexion (palm down in the T-pose) +y.
Limits left_limits(int joint) {
  switch (joint) {
    case kLeftHip:  // twist (z) in the middle: flexion and abduction are both large
      return {JointGroup::kHip, {X, Z, Y}, {{{-140, 60}, {-70, 70}, {-120, 60}}}};
    case kLeftKnee:  // a hinge: flexion 0..150, a few degrees of hyperextension and play
      return {JointGroup::kKnee, {X, Y, Z}, {{{-5, 150}, {-15, 15}, {-40, 40}}}};
    case kLeftAnkle:  // dorsi/plantar flexion, inversion/eversion (y: the foot's long axis)
      return {JointGroup::kAnkle, {X, Y, Z}, {{{-35, 60}, {-35, 35}, {-35, 35}}}};
    case kLeftFoot:  // toes
      return {JointGroup::kToe, {X, Y, Z}, {{{-60, 40}, {-25, 25}, {-25, 25}}}};
    case kSpine1:
    case kSpine2:
    case kSpine3:  // flexion / extension, twist, lateral bending, per vertebral segment
      return {JointGroup::kSpine, {X, Z, Y}, {{{-35, 50}, {-35, 35}, {-35, 35}}}};
    case kNeck:
      return {JointGroup::kNeck, {X, Z, Y}, {{{-45, 60}, {-60, 60}, {-40, 40}}}};
    case kHead:
      return {JointGroup::kHead, {X, Z, Y}, {{{-45, 50}, {-70, 70}, {-40, 40}}}};
    case kLeftCollar:  // protraction, rotation, elevation (shrug 40) / depression
      return {JointGroup::kCollar, {Z, X, Y}, {{{-35, 35}, {-35, 35}, {-40, 25}}}};
    case kLeftShoulder:  // twist (x) in the middle; arm down is y = +90, arm up y = -90
      return {JointGroup::kShoulder, {Z, X, Y}, {{{-160, 120}, {-100, 100}, {-130, 130}}}};
    case kLeftElbow:  // flexion 0..155, carrying angle in the middle, forearm twist last
      return {JointGroup::kElbow, {Z, Y, X}, {{{-155, 5}, {-25, 25}, {-90, 90}}}};
    case kLeftWrist:  // flexion / extension, radial / ulnar deviation, twist
      return {JointGroup::kWrist, {Y, Z, X}, {{{-80, 80}, {-40, 40}, {-90, 90}}}};
    case kLeftHand:  // the fingers as one segment
      return {JointGroup::kHand, {Y, Z, X}, {{{-60, 90}, {-20, 20}, {-30, 30}}}};
    default:
      return {JointGroup::kSpine, {X, Y, Z}, {{{0, 0}, {0, 0}, {0, 0}}}};
  }
}

// Right-side joints are the ones whose mirror comes first (kMirror[2] = 1, ...).
bool is_right(int joint) {
  return kMirror[joint] < joint;
}

}  // namespace

// Mirroring x -> -x keeps angles about x and negates those about y and z.
JointSpec joint_spec(int joint) {
  const bool right = is_right(joint);
  const Limits l = left_limits(right ? kMirror[joint] : joint);
  constexpr double kDeg = std::numbers::pi / 180.0;
  JointSpec spec;
  spec.group = l.group;
  spec.axes = l.axes;
  for (int i = 0; i < 3; ++i) {
    auto [lo, hi] = l.range_deg[i];
    if (right && l.axes[i] != X) std::tie(lo, hi) = std::pair(-hi, -lo);
    spec.range_rad[i] = {lo * kDeg, hi * kDeg};
  }
  return spec;
}

std::vector<std::pair<int, int>> excluded_body_pairs() {
  return {
      // PHC's exclusions (docs/physics.md): lumbar and chest, head and chest, each knee (the
      // shank body) with the other leg's ankle and foot and with its own foot, each
      // shoulder (upper arm) with the chest, whose capsule reaches the shoulder joints.
      {kSpine1, kSpine3},
      {kHead, kSpine3},
      {kLeftKnee, kRightAnkle},
      {kLeftKnee, kRightFoot},
      {kRightKnee, kLeftAnkle},
      {kRightKnee, kLeftFoot},
      {kLeftKnee, kLeftFoot},
      {kRightKnee, kRightFoot},
      {kLeftShoulder, kSpine3},
      {kRightShoulder, kSpine3},
      // Ours: the neck and the collars are siblings (children of Spine3) that meet at the
      // base of the neck in every pose, so they would be in contact all the time.
      {kNeck, kLeftCollar},
      {kNeck, kRightCollar},
  };
}

// de Leva P. (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
// J. Biomechanics 29(9):1223-1230, Table 4 (males), percent of body mass: head (with neck)
// 6.94, trunk 43.46 = upper 15.96 + middle 16.33 + lower 11.17, upper arm 2.71, forearm
// 1.62, hand 0.61, thigh 14.16, shank 4.33, foot 1.37. Split over the SMPL bodies (ours):
// lower trunk -> Pelvis; middle trunk halved -> Spine1, Spine2; upper trunk -> Spine3 less
// 1.0 for each collar (the shoulder girdle); head+neck -> Neck 1.0, Head 5.94; hand ->
// palm (Wrist) 2/3, fingers (Hand) 1/3; foot -> foot (Ankle) 3/4, toes (Foot) 1/4.
std::array<double, kNumJoints> segment_mass_fractions() {
  std::array<double, kNumJoints> f{};
  f[kPelvis] = 11.17;
  f[kSpine1] = f[kSpine2] = 16.33 / 2;
  f[kSpine3] = 15.96 - 2 * 1.0;
  f[kLeftCollar] = f[kRightCollar] = 1.0;
  f[kNeck] = 1.0;
  f[kHead] = 6.94 - 1.0;
  for (int side = 0; side < 2; ++side) {
    auto j = [side](int left) { return side == 0 ? left : kMirror[left]; };
    f[j(kLeftShoulder)] = 2.71;
    f[j(kLeftElbow)] = 1.62;
    f[j(kLeftWrist)] = 0.61 * 2.0 / 3.0;
    f[j(kLeftHand)] = 0.61 / 3.0;
    f[j(kLeftHip)] = 14.16;
    f[j(kLeftKnee)] = 4.33;
    f[j(kLeftAnkle)] = 1.37 * 0.75;
    f[j(kLeftFoot)] = 1.37 * 0.25;
  }
  for (double& v : f) v /= 100.0;
  return f;
}

// Radii and box sizes as fractions of height H (1.70 m body: 1 cm = 0.0059 H), chosen to
// match adult girths (Winter's and ANSUR's anthropometry: mid-thigh circumference ~0.30 H,
// calf ~0.22 H, upper arm ~0.17 H, forearm ~0.15 H, head breadth 0.09 H, foot breadth
// 0.055 H), and kept slim enough around the waist that arms hanging with a few degrees of
// abduction do not touch the trunk. The trunk is four capsules lying along x (left-right),
// whose radius is half the trunk's depth.
std::vector<PartGeom> part_geoms(const Skeleton& skeleton) {
  const double h = skeleton.height_m;
  auto offset = [&](int j) -> Vec3 { return skeleton.offsets.row(j).transpose(); };
  std::vector<PartGeom> g(kNumJoints);
  auto capsule = [&](int j, const Vec3& from, const Vec3& to, double radius) {
    g[j] = PartGeom{.joint = j,
                    .shape = PartGeom::Shape::kCapsule,
                    .from = from,
                    .to = to,
                    .radius_m = radius * h};
  };
  auto trunk = [&](int j, double centre_z, double half_width, double radius) {
    capsule(j, Vec3(-half_width * h, 0, centre_z), Vec3(half_width * h, 0, centre_z), radius);
  };
  auto box = [&](int j, const Vec3& lo, const Vec3& hi) {
    g[j] = PartGeom{.joint = j,
                    .shape = PartGeom::Shape::kBox,
                    .centre = 0.5 * (lo + hi),
                    .half_size = 0.5 * (hi - lo).cwiseAbs()};
  };

  trunk(kPelvis, 0.010 * h, 0.030, 0.055);
  trunk(kSpine1, 0.5 * offset(kSpine2).z(), 0.020, 0.050);
  trunk(kSpine2, 0.5 * offset(kSpine3).z(), 0.022, 0.050);
  trunk(kSpine3, 0.045 * h, 0.030, 0.060);
  capsule(kNeck, Vec3::Zero(), offset(kHead), 0.028);
  g[kHead] = PartGeom{.joint = kHead,
                      .shape = PartGeom::Shape::kSphere,
                      .centre = Vec3(0, -0.010 * h, 0.065 * h),
                      .radius_m = 0.060 * h};

  const double heel = 0.22 * skeleton.foot_length_m;  // the ankle is 22% of the foot from the heel
  for (int side = 0; side < 2; ++side) {
    auto j = [side](int left) { return side == 0 ? left : kMirror[left]; };
    const double s = side == 0 ? 1.0 : -1.0;  // +x on the left
    capsule(j(kLeftCollar), Vec3::Zero(), offset(j(kLeftShoulder)), 0.022);
    capsule(j(kLeftShoulder), Vec3::Zero(), offset(j(kLeftElbow)), 0.028);
    capsule(j(kLeftElbow), Vec3::Zero(), offset(j(kLeftWrist)), 0.021);
    // Palm from the wrist to the knuckles, fingers from there to the fingertips (the hand
    // segment is 0.108 H from the wrist, skeleton.cpp); palms face down in the T-pose.
    const double palm = std::abs(offset(j(kLeftHand)).x());
    const double fingers = std::max(0.108 * h - palm, 0.02 * h);
    box(j(kLeftWrist), Vec3(0, -0.024 * h, -0.010 * h), Vec3(s * palm, 0.024 * h, 0.010 * h));
    box(j(kLeftHand), Vec3(0, -0.022 * h, -0.008 * h), Vec3(s * fingers, 0.022 * h, 0.008 * h));
    capsule(j(kLeftHip), Vec3::Zero(), offset(j(kLeftKnee)), 0.040);
    capsule(j(kLeftKnee), Vec3::Zero(), offset(j(kLeftAnkle)), 0.030);
    // Foot from the heel to the ball (the Foot joint), sole at z = 0 in the rest pose; toes
    // from the ball to the tip of the foot.
    const Vec3 ball = offset(j(kLeftFoot));
    const double toe_length = std::max(skeleton.foot_length_m - heel + ball.y(), 0.02 * h);
    box(j(kLeftAnkle), Vec3(-0.026 * h, heel, -skeleton.ankle_height_m),
        Vec3(0.026 * h, ball.y(), -0.005 * h));
    const double ball_height = skeleton.ankle_height_m + ball.z();
    box(j(kLeftFoot), Vec3(-0.025 * h, 0, -ball_height), Vec3(0.025 * h, -toe_length, 0.005 * h));
  }
  return g;
}

}  // namespace dancerl::physics
