#include "synthesis/grounding.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "synthesis/clearance.hpp"

namespace dancerl::corpus {
namespace {

constexpr int kLiftRampFrames = 4;      // the weight leaves a foot over this many frames
constexpr int kTouchRampFrames = 3;     // and arrives on a new one over this many
constexpr double kMaxPlantTwist = 0.9;  // rad: the hip absorbs at most this much yaw
constexpr double kTurnOnTheSpot = 0.0;  // share of a turn the pelvis makes on the spot

size_t idx(int i) {
  return static_cast<size_t>(i);
}

}  // namespace

// Per-frame work of one block.
struct Grounder::Work {
  Pose raw;   // the choreography's pose, heading applied
  Pose pose;  // the grounded pose
  Vec3 root = Vec3::Zero();
  std::array<Vec3, 2> raw_rel;  // ankle relative to the root in the raw pose (world axes)
  std::array<Vec3, 2> anchor;   // pinned ankle position of a planted foot
  std::array<double, 2> anchor_yaw = {0, 0};
  std::array<double, 2> twist = {0, 0};
  Vec3 offset_world = Vec3::Zero();
  double drop = 0;  // how far the pelvis must come down for the planted legs to reach
};

Grounder::Grounder(const motion::Skeleton& skeleton, GroundingConfig config)
    : skeleton_(skeleton), config_(std::move(config)), sole_(sole_geometry(skeleton)) {}

Vec2 Grounder::position_xy() const {
  return roots_.empty() ? config_.start_xy : Vec2(roots_.back().x(), roots_.back().y());
}

double Grounder::skate_profile(int frame, Vec2* velocity) const {
  for (const SkateWindow& w : config_.skate) {
    if (frame < w.start_frame || frame >= w.end_frame) continue;
    *velocity = w.velocity;
    const double in = std::min(1.0, (frame - w.start_frame + 1) / 5.0);
    const double out = std::min(1.0, (w.end_frame - frame) / 5.0);
    return std::min(in, out);
  }
  return 0.0;
}

// Effective weight on the left foot: the pose's weight, taken off a foot before it lifts
// and put on a new one gradually, so the root never jumps when support changes.
std::vector<double> Grounder::support_weights(const std::vector<FrameIntent>& block) const {
  const int n = static_cast<int>(block.size());
  std::vector<double> weight_left(idx(n), 0.5);
  std::array<std::vector<int>, 2> to_lift, since_touch;
  for (int s = 0; s < 2; ++s) {
    to_lift[idx(s)].resize(idx(n));
    since_touch[idx(s)].resize(idx(n));
    int next = 1 << 20;
    for (int i = n - 1; i >= 0; --i) {
      next = block[idx(i)].planted[idx(s)] ? next + 1 : 0;
      to_lift[idx(s)][idx(i)] = next;
    }
    int since = anchors_[idx(s)].set ? anchors_[idx(s)].since_touch + 1 : 0;
    for (int i = 0; i < n; ++i) {
      if (block[idx(i)].planted[idx(s)]) {
        since_touch[idx(s)][idx(i)] = since++;
      } else {
        since = 0;
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    std::array<double, 2> w = {block[idx(i)].weight_left, 1.0 - block[idx(i)].weight_left};
    for (int s = 0; s < 2; ++s) {
      if (!block[idx(i)].planted[idx(s)]) {
        w[idx(s)] = 0;
        continue;
      }
      w[idx(s)] *= std::min(1.0, to_lift[idx(s)][idx(i)] / double(kLiftRampFrames)) *
                   std::min(1.0, (since_touch[idx(s)][idx(i)] + 1) / double(kTouchRampFrames));
    }
    weight_left[idx(i)] = w[0] + w[1] > 1e-9 ? w[0] / (w[0] + w[1]) : 0.5;
  }
  return weight_left;
}

// Pass 1: the root of every grounded frame, anchors at touch-down, and how far the pelvis
// must come down for the planted legs to reach.
void Grounder::place_roots(const std::vector<FrameIntent>& block,
                           const std::vector<double>& weight_left, const BlockConstants& c,
                           std::vector<Work>& work) {
  const int n = static_cast<int>(block.size());
  const int first_frame = frames();
  const double dt = c.dt, ankle_h = c.ankle_h, leg_reach = c.leg_reach;
  Vec3 last_grounded_root =
      roots_.empty() ? Vec3(config_.start_xy.x(), config_.start_xy.y(), 0.0) : roots_.back();
  bool have_grounded = !roots_.empty();
  Vec2 flight_travel = Vec2::Zero();
  for (int i = 0; i < n; ++i) {
    const FrameIntent& in = block[idx(i)];
    Work& k = work[idx(i)];
    const Quat heading = rot_z(in.heading);
    k.raw = in.pose;
    k.raw.local[0] = (heading * in.pose.local[0]).normalized();
    const PoseFk rel = pose_fk(k.raw, Vec3::Zero(), skeleton_);
    for (int s = 0; s < 2; ++s) k.raw_rel[idx(s)] = rel.position[idx(leg_joints(Side(s)).ankle)];
    k.offset_world = heading * in.pelvis_offset;
    if (in.airborne) {
      for (Anchor& a : anchors_) a.set = false;
      const Vec3 v = heading * Vec3(in.flight_velocity.x(), in.flight_velocity.y(), 0.0);
      flight_travel += dt * Vec2(v.x(), v.y());
      continue;
    }
    Vec2 skate_velocity;
    const double skate = skate_profile(first_frame + i, &skate_velocity);
    int anchored = 0;
    for (int s = 0; s < 2; ++s) {
      Anchor& a = anchors_[idx(s)];
      if (!in.planted[idx(s)] || !a.set) continue;
      ++anchored;
      if (skate > 0) {
        const Vec3 d = skate * dt * Vec3(skate_velocity.x(), skate_velocity.y(), 0.0);
        a.world += d;
        a.estimate += d;
      }
    }
    Vec3 estimate = Vec3::Zero();
    if (anchored > 0) {
      double total = 0;
      for (int s = 0; s < 2; ++s) {
        const Anchor& a = anchors_[idx(s)];
        if (!in.planted[idx(s)] || !a.set) continue;
        double w = s == kLeft ? weight_left[idx(i)] : 1.0 - weight_left[idx(i)];
        if (anchored == 1) w = 1.0;
        // In a turn the pelvis neither swings all the way round the planted foot (the leg
        // kept as it is) nor turns on the spot (the leg slanting ever more): half of the
        // heading turned since touch-down is taken back, half swings the pelvis round.
        const Vec3 rel_then = rot_z(kTurnOnTheSpot * (a.heading - in.heading)) * k.raw_rel[idx(s)];
        estimate += w * (a.estimate - rel_then);
        total += w;
      }
      if (total > 1e-9) estimate /= total;
    } else {
      // The first frame, or a landing: the lowest planted ankle on the floor.
      double lowest = 1e9;
      for (int s = 0; s < 2; ++s)
        if (in.planted[idx(s)]) lowest = std::min(lowest, k.raw_rel[idx(s)].z());
      const Vec2 xy = (have_grounded ? Vec2(last_grounded_root.x(), last_grounded_root.y())
                                     : config_.start_xy) +
                      flight_travel;
      estimate = Vec3(xy.x(), xy.y(), ankle_h - lowest);
    }
    k.root = estimate + k.offset_world;
    for (int s = 0; s < 2; ++s) {
      Anchor& a = anchors_[idx(s)];
      if (!in.planted[idx(s)]) {
        a.set = false;
        continue;
      }
      if (!a.set) {
        a.set = true;
        a.world = k.root + k.raw_rel[idx(s)];
        a.world.z() = ankle_h;
        a.yaw = forward_yaw(rel.global[idx(leg_joints(Side(s)).ankle)]);
        a.estimate = a.world - k.offset_world;
        a.heading = in.heading;
        a.since_touch = 0;
      } else {
        ++a.since_touch;
      }
      k.anchor[idx(s)] = a.world;
      k.anchor_yaw[idx(s)] = a.yaw;
      // A planted leg cannot stretch beyond its length: how far the pelvis must come down.
      const Vec3 hip = k.root + rel.position[idx(leg_joints(Side(s)).hip)];
      const double dxy = std::hypot(a.world.x() - hip.x(), a.world.y() - hip.y());
      const double z_max = dxy < leg_reach
                               ? a.world.z() + std::sqrt(leg_reach * leg_reach - dxy * dxy)
                               : a.world.z();
      k.drop = std::max(k.drop, hip.z() - z_max);
    }
    last_grounded_root = k.root;
    have_grounded = true;
    flight_travel = Vec2::Zero();
  }
}

// The pelvis comes down where the planted legs need it, eased in over a few frames
// before (and out after) so that no leg ever has to snap straight.
void Grounder::lower_pelvis(const std::vector<FrameIntent>& block, std::vector<Work>& work) {
  const int n = static_cast<int>(block.size());
  constexpr int kRadius = 6;
  std::vector<double> lowered(idx(n), 0.0);
  for (int i = 0; i < n; ++i) {
    if (block[idx(i)].airborne) continue;
    double d = last_drop_ * smoothstep(1.0 - double(i + 1) / kRadius);
    for (int j = std::max(0, i - kRadius); j <= std::min(n - 1, i + kRadius); ++j)
      d = std::max(d, work[idx(j)].drop * smoothstep(1.0 - std::abs(i - j) / double(kRadius)));
    lowered[idx(i)] = d;
  }
  for (int i = 0; i < n; ++i) work[idx(i)].root.z() -= lowered[idx(i)];
  last_drop_ = lowered[idx(n - 1)];
}

// Flights: a parabola through the last grounded root and the landing root.
void Grounder::fly(const std::vector<FrameIntent>& block, double dt,
                   std::vector<Work>& work) const {
  const int n = static_cast<int>(block.size());
  for (int i = 0; i < n;) {
    if (!block[idx(i)].airborne) {
      ++i;
      continue;
    }
    const int a = i;
    while (i < n && block[idx(i)].airborne) ++i;
    const int b = i;  // first frame on the ground again (< n: the last frame is planted)
    const Vec3 r0 =
        a > 0 ? work[idx(a - 1)].root : (roots_.empty() ? work[idx(b)].root : roots_.back());
    const Vec3 r1 = work[idx(b)].root;
    const double total = (b - a + 1) * dt;
    for (int f = a; f < b; ++f) {
      const double tau = (f - a + 1) * dt;
      Vec3 r = r0 + (r1 - r0) * (tau / total);
      r.z() += 0.5 * config_.gravity * tau * (total - tau);
      work[idx(f)].root = r;
    }
  }
}

// Pass 2: pin every planted foot, flat, its yaw held by a twist of the hip.
void Grounder::pin_feet(const std::vector<FrameIntent>& block, std::vector<Work>& work) {
  const int n = static_cast<int>(block.size());
  for (int i = 0; i < n; ++i) {
    Work& k = work[idx(i)];
    k.pose = k.raw;
    for (int s = 0; s < 2; ++s) {
      if (!block[idx(i)].planted[idx(s)]) continue;
      const Side side = Side(s);
      solve_leg(k.pose, side, k.root, skeleton_, k.anchor[idx(s)]);
      const PoseFk fk = pose_fk(k.pose, k.root, skeleton_);
      // The hip turns the leg so the shank faces the way the foot was planted, as far as a
      // hip turns (kMaxPlantTwist from the pelvis); beyond that the ankle takes the rest.
      const double shank_yaw = forward_yaw(fk.global[idx(leg_joints(side).knee)]);
      const double pelvis_yaw = forward_yaw(fk.global[0]);
      const double hip_turn = wrap_angle(k.anchor_yaw[idx(s)] - pelvis_yaw);
      max_plant_yaw_error_ = std::max(max_plant_yaw_error_, std::abs(hip_turn));
      const double wanted = pelvis_yaw + std::clamp(hip_turn, -kMaxPlantTwist, kMaxPlantTwist);
      const double twist = wrap_angle(wanted - shank_yaw);
      twist_leg(k.pose, side, k.root, skeleton_, twist);
      k.twist[idx(s)] = twist;
      set_foot_global(k.pose, side, k.root, skeleton_, rot_z(k.anchor_yaw[idx(s)]));
    }
  }
}

// Pass 3: swinging feet, from lift-off to touch-down.
void Grounder::swing_feet(const std::vector<FrameIntent>& block, const BlockConstants& c,
                          std::vector<Work>& work) const {
  const int n = static_cast<int>(block.size());
  const double ankle_h = c.ankle_h;
  for (int s = 0; s < 2; ++s) {
    const Side side = Side(s);
    const LegJoints joints = leg_joints(side);
    for (int i = 0; i < n;) {
      if (block[idx(i)].planted[idx(s)]) {
        ++i;
        continue;
      }
      const int a = i;
      while (i < n && !block[idx(i)].planted[idx(s)]) ++i;
      const int b = i;
      FootEnd start;
      if (a > 0) {
        const Work& p = work[idx(a - 1)];
        start = {p.anchor[idx(s)], p.root + p.raw_rel[idx(s)], p.anchor_yaw[idx(s)],
                 p.twist[idx(s)]};
      } else if (!poses_.empty()) {
        start = last_[idx(s)];
      } else {
        const Work& p = work[0];
        start = {p.root + p.raw_rel[idx(s)], p.root + p.raw_rel[idx(s)], 0.0, 0.0};
      }
      const Work& e = work[idx(b)];
      const Vec3 end_ankle = e.anchor[idx(s)];
      const Vec3 c_start = start.ankle - start.raw_ankle;
      const Vec3 c_end = end_ankle - (e.root + e.raw_rel[idx(s)]);
      const double distance =
          std::hypot(end_ankle.x() - start.ankle.x(), end_ankle.y() - start.ankle.y());
      const double lift = config_.swing_clearance_m * (0.6 + 0.8 * std::min(1.0, distance / 0.3));
      const double yaw_change = wrap_angle(e.anchor_yaw[idx(s)] - start.yaw);
      const int length = b - a + 1;
      for (int f = a; f < b; ++f) {
        Work& k = work[idx(f)];
        const double u = double(f - a + 1) / length;
        const double w = smoothstep(u);
        Vec3 target = k.root + k.raw_rel[idx(s)] + (1.0 - w) * c_start + w * c_end;
        // Near lift-off and touch-down the foot rises and sets down almost vertically: its
        // floor position eases from / into the pinned one.
        const double settle = std::max(1.0 - smoothstep(u / 0.3), smoothstep((u - 0.7) / 0.3));
        const Vec3& pinned = u < 0.5 ? start.ankle : end_ankle;
        target.x() += settle * (pinned.x() - target.x());
        target.y() += settle * (pinned.y() - target.y());
        // The sole clears the floor by at least `clearance` (raised until it does).
        const double clearance = lift * std::sin(std::numbers::pi * u);
        const double edge = std::min(1.0, std::min(f - a + 1, b - f) / 3.0);
        const Quat flat = rot_z(start.yaw + w * yaw_change);
        // The hip's twist of the planted leg fades out right after lift-off and back in just
        // before touch-down, while the knee is nearly straight: twisting a bent swing leg
        // about its hip-to-ankle line would swing the knee sideways.
        const double twist = (1.0 - smoothstep(u / 0.35)) * start.twist +
                             smoothstep((u - 0.65) / 0.35) * e.twist[idx(s)];
        for (int iteration = 0; iteration < 6; ++iteration) {
          solve_leg(k.pose, side, k.root, skeleton_, target);
          twist_leg(k.pose, side, k.root, skeleton_, twist);
          // A foot near the floor swings flat (turning from its lift-off to its landing
          // yaw) so its toes clear the floor; high up (a kick, a jump) it takes the pose's
          // own ankle, toes pointed.
          k.pose.local[idx(joints.ankle)] = k.raw.local[idx(joints.ankle)];
          const PoseFk fk = pose_fk(k.pose, k.root, skeleton_);
          const double height = fk.position[idx(joints.ankle)].z() - ankle_h;
          const double own = edge * smoothstep((height - 0.03) / 0.2);
          const Quat foot = motion::slerp(flat, fk.global[idx(joints.ankle)], own);
          k.pose.local[idx(joints.ankle)] =
              (fk.global[idx(joints.knee)].conjugate() * foot).normalized();
          k.pose.local[idx(joints.foot)] =
              motion::slerp(Quat::Identity(), k.raw.local[idx(joints.foot)], own);
          const PoseFk now = pose_fk(k.pose, k.root, skeleton_);
          // A swinging leg passes the other one with a centimetre to spare.
          const BodyVolumes v = body_volumes(now, skeleton_);
          const size_t me = idx(s), other = 1 - me;
          double depth = 0;
          Vec3 away = Vec3::Zero();
          for (const Capsule* mine : {&v.thigh[me], &v.shank[me]}) {
            for (const Capsule* theirs : {&v.thigh[other], &v.shank[other]}) {
              Vec3 on_mine, on_theirs;
              const double d = overlap(*mine, *theirs, &on_mine, &on_theirs) + 0.01;
              if (d <= depth) continue;
              depth = d;
              away = on_mine - on_theirs;
              away.z() = 0;
              if (away.norm() < 1e-9) away = now.global[0] * Vec3(side_sign(side), 0, 0);
              away = away.normalized() * d * (mine == &v.shank[me] ? 1.0 : 2.0);
            }
          }
          const double low = lowest_sole_z(sole_, now, side);
          if (low >= clearance - 1e-4 && low >= 0.0 && (depth <= 1e-4 || settle > 0.999)) break;
          if (low < clearance) target.z() += clearance - low + 1e-3;
          target += (1.0 - settle) * away;  // not while setting down or lifting off
        }
      }
    }
  }
}

void Grounder::add_block(std::vector<FrameIntent> block) {
  const int n = static_cast<int>(block.size());
  if (n == 0) return;
  block.back().planted = {true, true};
  block.back().airborne = false;
  for (FrameIntent& f : block)
    if (f.airborne) f.planted = {false, false};
  BlockConstants c;
  c.dt = 1.0 / config_.fps;
  c.ankle_h = skeleton_.ankle_height_m;
  const Vec3 o_knee = skeleton_.offsets.row(motion::kLeftKnee).transpose();
  const Vec3 o_ankle = skeleton_.offsets.row(motion::kLeftAnkle).transpose();
  c.leg_reach = o_knee.norm() + o_ankle.norm() - 0.004;

  const std::vector<double> weight_left = support_weights(block);
  std::vector<Work> work(idx(n));
  place_roots(block, weight_left, c, work);
  lower_pelvis(block, work);
  fly(block, c.dt, work);
  pin_feet(block, work);
  swing_feet(block, c, work);

  for (int i = 0; i < n; ++i) {
    poses_.push_back(work[idx(i)].pose);
    roots_.push_back(work[idx(i)].root);
    planted_.push_back(block[idx(i)].planted);
    airborne_.push_back(block[idx(i)].airborne);
  }
  const Work& last = work[idx(n - 1)];
  for (int s = 0; s < 2; ++s) {
    last_[idx(s)] = {last.anchor[idx(s)], last.root + last.raw_rel[idx(s)], last.anchor_yaw[idx(s)],
                     last.twist[idx(s)]};
  }
}

motion::Motion Grounder::motion() const {
  return to_motion(poses_, roots_, config_.fps);
}

}  // namespace dancerl::corpus
