#include "core/metrics/body_model.hpp"

#include <algorithm>

namespace dancerl::metrics {
namespace {

using motion::Joint;

// Thicknesses as fractions of standing height H; the table and its reasons are in the header.
constexpr double kPelvisRadius = 0.053;
constexpr double kThighRadius = 0.035;
constexpr double kShinRadius = 0.026;
constexpr double kFootHalfWidth = 0.023;
constexpr double kHeelBehindAnkle = 0.22;  // of foot length (skeleton.cpp: ankle 22% from heel)
constexpr double kToeHeight = 0.020;
constexpr double kSpine1HalfLength = 0.025, kSpine1Radius = 0.045;
constexpr double kSpine2HalfLength = 0.025, kSpine2Radius = 0.046;
constexpr double kChestHalfLength = 0.045, kChestRadius = 0.058;
constexpr double kNeckRadius = 0.026;
constexpr double kCollarStart = 0.4;  // of the way from the collar joint to the shoulder
constexpr double kCollarRadius = 0.020;
constexpr double kHeadCentreAbove = 0.065, kHeadCentreForward = 0.010, kHeadRadius = 0.056;
constexpr double kUpperArmRadius = 0.026;
constexpr double kForearmRadius = 0.019;
constexpr double kPalmHalfWidth = 0.022, kPalmHalfThickness = 0.0075;
constexpr double kFingersLength = 0.054, kFingersHalfWidth = 0.020, kFingersHalfThickness = 0.006;

BodyPart capsule(int joint, const Vec3& from, const Vec3& to, double radius) {
  BodyPart p;
  p.joint = joint;
  p.shape = BodyPart::Shape::kCapsule;
  p.from = from;
  p.to = to;
  p.radius_m = radius;
  return p;
}

BodyPart sphere(int joint, const Vec3& centre, double radius) {
  BodyPart p;
  p.joint = joint;
  p.shape = BodyPart::Shape::kSphere;
  p.from = centre;
  p.radius_m = radius;
  return p;
}

BodyPart box(int joint, const Vec3& centre, const Vec3& half_size) {
  BodyPart p;
  p.joint = joint;
  p.shape = BodyPart::Shape::kBox;
  p.from = centre;
  p.half_size_m = half_size;
  return p;
}

// Squared distance from q to the segment a-b.
double squared_distance_to_segment(const Vec3& q, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + t * ab)).squaredNorm();
}

}  // namespace

BodyModel default_body_model(const motion::Skeleton& skeleton) {
  const double h = skeleton.height_m;
  auto offset = [&](int j) -> Vec3 { return skeleton.offsets.row(j).transpose(); };
  BodyModel model;
  auto& parts = model.parts;

  parts.push_back(sphere(motion::kPelvis, Vec3::Zero(), kPelvisRadius * h));
  for (int side = 0; side < 2; ++side) {
    const int hip = side == 0 ? motion::kLeftHip : motion::kRightHip;
    const int knee = side == 0 ? motion::kLeftKnee : motion::kRightKnee;
    const int ankle = side == 0 ? motion::kLeftAnkle : motion::kRightAnkle;
    const int foot = side == 0 ? motion::kLeftFoot : motion::kRightFoot;
    parts.push_back(capsule(hip, Vec3::Zero(), offset(knee), kThighRadius * h));
    parts.push_back(capsule(knee, Vec3::Zero(), offset(ankle), kShinRadius * h));
    // Foot: heel to ball along the foot joint's direction (-y), sole to the ankle joint.
    const Vec3 ball = offset(foot);
    const double heel_y = kHeelBehindAnkle * skeleton.foot_length_m;
    const double sole_z = -skeleton.ankle_height_m;
    parts.push_back(box(ankle, Vec3(0, 0.5 * (heel_y + ball.y()), 0.5 * sole_z),
                        Vec3(kFootHalfWidth * h, 0.5 * (heel_y - ball.y()), -0.5 * sole_z)));
    // Toes: ball to the tip (the foot is foot_length long from the heel), sole to kToeHeight.
    const double tip_y = heel_y - skeleton.foot_length_m - ball.y();  // in the foot frame
    const double toe_sole_z = sole_z - ball.z();                      // the sole, foot frame
    parts.push_back(box(foot, Vec3(0, 0.5 * tip_y, toe_sole_z + 0.5 * kToeHeight * h),
                        Vec3(kFootHalfWidth * h, -0.5 * tip_y, 0.5 * kToeHeight * h)));
  }

  // Torso: horizontal capsules half-way between each spine joint and the next.
  const Vec3 x_axis = Vec3::UnitX();
  auto torso = [&](int joint, int next, double half_length, double radius) {
    const Vec3 centre = 0.5 * offset(next);
    parts.push_back(capsule(joint, centre - half_length * h * x_axis,
                            centre + half_length * h * x_axis, radius * h));
  };
  torso(motion::kSpine1, motion::kSpine2, kSpine1HalfLength, kSpine1Radius);
  torso(motion::kSpine2, motion::kSpine3, kSpine2HalfLength, kSpine2Radius);
  torso(motion::kSpine3, motion::kNeck, kChestHalfLength, kChestRadius);
  parts.push_back(capsule(motion::kNeck, Vec3::Zero(), offset(motion::kHead), kNeckRadius * h));
  parts.push_back(sphere(motion::kHead, Vec3(0, -kHeadCentreForward * h, kHeadCentreAbove * h),
                         kHeadRadius * h));

  for (int side = 0; side < 2; ++side) {
    const int collar = side == 0 ? motion::kLeftCollar : motion::kRightCollar;
    const int shoulder = side == 0 ? motion::kLeftShoulder : motion::kRightShoulder;
    const int elbow = side == 0 ? motion::kLeftElbow : motion::kRightElbow;
    const int wrist = side == 0 ? motion::kLeftWrist : motion::kRightWrist;
    const int hand = side == 0 ? motion::kLeftHand : motion::kRightHand;
    parts.push_back(
        capsule(collar, kCollarStart * offset(shoulder), offset(shoulder), kCollarRadius * h));
    parts.push_back(capsule(shoulder, Vec3::Zero(), offset(elbow), kUpperArmRadius * h));
    parts.push_back(capsule(elbow, Vec3::Zero(), offset(wrist), kForearmRadius * h));
    // Palm and fingers: boxes along the hand's direction (x in the rest pose, palm down).
    const Vec3 palm = offset(hand);
    parts.push_back(box(wrist, 0.5 * palm,
                        Vec3(0.5 * palm.norm(), kPalmHalfWidth * h, kPalmHalfThickness * h)));
    const double sign = palm.x() >= 0 ? 1.0 : -1.0;
    parts.push_back(
        box(hand, Vec3(sign * 0.5 * kFingersLength * h, 0, 0),
            Vec3(0.5 * kFingersLength * h, kFingersHalfWidth * h, kFingersHalfThickness * h)));
  }

  model.excluded_pairs.assign(kPhcExcludedPairs.begin(), kPhcExcludedPairs.end());
  return model;
}

bool collides(const BodyModel& model, int a, int b) {
  if (a == b) return false;
  if (motion::kParents[a] == b || motion::kParents[b] == a) return false;
  for (const auto& [x, y] : model.excluded_pairs)
    if ((x == a && y == b) || (x == b && y == a)) return false;
  return true;
}

std::array<std::uint32_t, motion::kNumJoints> collision_masks(const BodyModel& model) {
  std::array<std::uint32_t, motion::kNumJoints> masks{};
  for (int a = 0; a < motion::kNumJoints; ++a)
    for (int b = 0; b < motion::kNumJoints; ++b)
      if (collides(model, a, b)) masks[a] |= 1u << b;
  return masks;
}

bool contains(const BodyPart& part, const Vec3& q) {
  switch (part.shape) {
    case BodyPart::Shape::kSphere:
      return (q - part.from).squaredNorm() < part.radius_m * part.radius_m;
    case BodyPart::Shape::kCapsule:
      return squared_distance_to_segment(q, part.from, part.to) < part.radius_m * part.radius_m;
    case BodyPart::Shape::kBox:
      return ((q - part.from).cwiseAbs().array() < part.half_size_m.array()).all();
  }
  return false;
}

BoundingCapsule bounding_capsule(const BodyPart& part) {
  switch (part.shape) {
    case BodyPart::Shape::kSphere:
      return {part.from, part.from, part.radius_m};
    case BodyPart::Shape::kCapsule:
      return {part.from, part.to, part.radius_m};
    case BodyPart::Shape::kBox: {
      int longest = 0;
      part.half_size_m.maxCoeff(&longest);
      Vec3 axis = Vec3::Zero();
      axis[longest] = part.half_size_m[longest];
      Vec3 rest = part.half_size_m;
      rest[longest] = 0;
      return {part.from - axis, part.from + axis, rest.norm()};
    }
  }
  return {part.from, part.from, 0.0};
}

double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  constexpr double kEps = 1e-18;
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) return r.norm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kEps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

}  // namespace dancerl::metrics
