// Moves in place on both feet: bounces, squats, waves, pumps, rolls, sways, points, and
// the finishing pose. The body hits each beat (down, up, out) and flows in between.

#include <algorithm>
#include <cmath>

#include "synthesis/move_helpers.hpp"

namespace dancerl::corpus::moves {
namespace {

// The shoulder girdle: `shrug` > 0 raises the outer end of the collar bone.
void set_collar(Pose& pose, Side side, double shrug) {
  const int joint = side == kLeft ? motion::kLeftCollar : motion::kRightCollar;
  pose.local[static_cast<size_t>(joint)] = rot_y(-side_sign(side) * shrug);
}

Vec3 neutral_arm(const MoveContext& c) {
  return dir(std::sin(c.arm_open), 0.08, -std::cos(c.arm_open));
}

// Fades a move in over its first and out over its last `fade` beats.
double envelope(double b, double beats, double fade) {
  return ramp(b, 0.0, fade) * (1.0 - ramp(b, beats - fade, beats));
}

}  // namespace

// Knees bounce down on every beat; arms bent and swinging, shoulders shrugging, or a
// side-to-side weight shift.
MoveFrame bounce(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double down = hit(b);
  const double sway = std::cos(kPi * b);
  f.pelvis_offset = Vec3(0, 0.01 * down, -0.05 * a * down);
  switch (((c.variant % 3) + 3) % 3) {
    case 0:
      for (const Side s : {kLeft, kRight}) {
        const double swing = 0.35 * std::cos(kPi * b) * side_sign(s);
        set_arm(f.pose, s, dir(0.25, 0.35 + swing, -0.85), 1.5 + 0.2 * down, Vec3(0, 1, 0.5));
      }
      break;
    case 1:
      for (const Side s : {kLeft, kRight}) {
        const double up = hit(0.5 * (b + (s == kLeft ? 0.0 : 1.0)));
        set_collar(f.pose, s, 0.25 * a * up);
        set_arm(f.pose, s, dir(0.3, 0.2, -0.9), 0.9, Vec3(0, 1, 0));
      }
      break;
    default:
      f.pelvis_offset.x() = 0.035 * a * sway;
      f.weight_left = 0.5 + 0.3 * sway;
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, dir(0.35, 0.3 - 0.2 * sway * side_sign(s), -0.85), 1.2, Vec3(0, 1, 0.3));
  }
  set_trunk(f.pose, c.lean + 0.08 * a * down, 0.03 * sway, 0.1 * sway);
  set_head(f.pose, 0.18 * a * down, 0, 0);
  return f;
}

// Down into a squat on beats 1 and 3, up on 2 and 4: hips back, trunk forwards, arms out
// in front for balance (or a clap at the bottom).
MoveFrame squat(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  // Down on beats 1 and 3, up again on 2 and 4.
  const double depth =
      eased(b, {{0.3, 0}, {1.0, 1}, {1.3, 1}, {2.0, 0}, {2.3, 0}, {3.0, 1}, {3.3, 1}, {3.95, 0}});
  f.pelvis_offset = Vec3(0, 0.08 * depth, -0.21 * a * depth);
  const bool clap = c.variant % 2 == 1;
  for (const Side s : {kLeft, kRight}) {
    const Vec3 front = clap ? dir(0.1, 1.0, -0.05) : dir(0.2, 1.0, 0.05);
    set_arm(f.pose, s, mix(neutral_arm(c), front, depth),
            lerp(c.elbow_bend, clap ? 1.2 : 0.2, depth),
            mix(Vec3(0, 1, 0), clap ? Vec3(-1, 0.3, 0.3) : Vec3(0, 0, 1), depth));
  }
  set_trunk(f.pose, c.lean + 0.45 * depth, 0, 0);
  set_head(f.pose, -0.4 * depth, 0, 0);
  return f;
}

// A wave that runs along the arms held out to the sides, from the left hand through the
// shoulders to the right hand (beats 1-2) and back (beats 3-4).
MoveFrame arm_wave(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double env = envelope(b, 4.0, 0.35);
  // The crest moves on between beats and pauses on them (a popping wave).
  const double s_b = stepwise(b);
  const double crest = b < 2.0 ? -0.15 + 1.3 * (s_b / 2.0) : 1.15 - 1.3 * ((s_b - 2.0) / 2.0);
  const auto bump = [&](double s) { return std::exp(-std::pow((s - crest) / 0.13, 2.0)); };
  for (const Side s : {kLeft, kRight}) {
    // Chain positions: left hand 0, left elbow .17, left shoulder .33, chest .5, mirrored.
    const auto at = [&](double p) { return bump(s == kLeft ? p : 1.0 - p); };
    const double e = 0.5 * a * at(0.33) - 0.15;
    const Vec3 out(std::cos(e), 0.15, std::sin(e));
    set_arm(f.pose, s, mix(neutral_arm(c), out, env),
            lerp(c.elbow_bend, 0.15 + 1.1 * a * at(0.17), env), Vec3(0, 0, 1), 0.8 * env * at(0.0));
    set_collar(f.pose, s, 0.22 * env * at(0.42));
  }
  const double chest = bump(0.42) - bump(0.58);
  f.pelvis_offset = Vec3(0.03 * env * (0.5 - crest), 0, -0.025 * hit(b));
  set_trunk(f.pose, c.lean, 0.12 * env * chest, 0);
  set_head(f.pose, 0, 0.15 * env * chest, 0.2 * env * (0.5 - crest));
  return f;
}

// Fists pumped up on the beat (both, alternating, or one with the other hand on the hip),
// knees bouncing.
MoveFrame arm_pump(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double down = hit(b);
  const int variant = ((c.variant % 3) + 3) % 3;
  const double env = envelope(b, 4.0, 0.25);
  for (const Side s : {kLeft, kRight}) {
    double p = hit(b);
    if (variant == 1) p = hit((b - (s == kLeft ? 0.0 : 1.0)) / 2.0);
    if (variant == 2 && s == kRight) {  // hand on the hip
      set_arm(f.pose, s, mix(neutral_arm(c), dir(0.65, -0.25, -0.7), env),
              lerp(c.elbow_bend, 1.9, env), Vec3(-1, 0.6, 0));
      continue;
    }
    const Vec3 pumped = dir(0.3, 0.25, 0.95), chambered = dir(0.6, 0.35, 0.1);
    set_arm(f.pose, s, mix(neutral_arm(c), mix(chambered, pumped, p), env),
            c.elbow_bend + env * (1.9 - 1.75 * p * a - c.elbow_bend), Vec3(0, 0, 1));
  }
  f.pelvis_offset = Vec3(0, 0, -0.05 * a * down);
  set_trunk(f.pose, c.lean + 0.04 * down, 0, 0);
  set_head(f.pose, 0.15 * down, 0, 0);
  return f;
}

// A wave through the trunk, chest first and hips after, once every two beats.
MoveFrame body_roll(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude * envelope(b, 4.0, 0.5);
  const double ph = kPi * stepwise(b);  // the roll flows between beats, settles on them
  const double pelvis_tilt = 0.16 * a * std::sin(ph - 1.3);
  f.pose.local[0] = rot_x(pelvis_tilt);
  f.pelvis_offset = Vec3(0, 0.06 * a * std::sin(ph - 1.3), -0.03 * a * (1.0 - std::cos(ph - 2.2)));
  set_trunk(f.pose, c.lean + 0.3 * a * std::sin(ph) - pelvis_tilt, 0, 0);
  set_head(f.pose, -0.2 * a * std::sin(ph + 0.7), 0, 0);
  for (const Side s : {kLeft, kRight})
    set_arm(f.pose, s, dir(0.25, 0.15 + 0.2 * a * std::sin(ph - 0.8), -0.9),
            0.5 + 0.2 * a * std::sin(ph - 1.5), Vec3(0, 1, 0.3));
  return f;
}

// The hips swing to the left on beats 1 and 3 and to the right on 2 and 4, the pelvis
// rolling with them and the trunk keeping the shoulders level.
MoveFrame hip_sway(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double env = envelope(b, 4.0, 0.3);
  const double cx = std::cos(kPi * b);
  const double x = env * std::copysign(std::pow(std::abs(cx), 0.6), cx);
  f.pose.local[0] = rot_y(-0.13 * a * x);
  f.pelvis_offset = Vec3(0.065 * a * x, 0, -0.025 * a * (1.0 - std::abs(x)));
  f.weight_left = 0.5 + 0.35 * x;
  switch (((c.variant % 3) + 3) % 3) {
    case 0:  // hands at the chest, forearms swinging with the hips
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, dir(0.3, 0.3 - 0.15 * x * side_sign(s), -0.9), 1.7, Vec3(-0.3, 1, 0.4));
      break;
    case 1:  // arms low, swinging against the hips
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, dir(0.45 - 0.25 * x * side_sign(s), 0.2, -0.85), 0.5, Vec3(0, 1, 0));
      break;
    default:  // hands up, swaying overhead
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, mix(neutral_arm(c), dir(0.3, 0.15, 0.95), env), 0.5, Vec3(-1, 0, 0));
  }
  set_trunk(f.pose, c.lean, 0.16 * a * x, -0.06 * x);
  set_head(f.pose, 0, -0.08 * x, 0);
  return f;
}

// Disco point: the left arm points up and out on beats 1 and 3 and down across the body on
// 2 and 4, the right hand on the hip, the hips answering.
MoveFrame point(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double env = envelope(b, 4.0, 0.25);
  const double down = eased(b, {{0.6, 0}, {1.0, 1}, {1.6, 1}, {2.0, 0}, {2.6, 0}, {3.0, 1}});
  const Vec3 up = dir(0.5, 0.3, 0.85), across = dir(-0.3, 0.55, -0.8);
  set_arm(f.pose, kLeft, mix(neutral_arm(c), mix(up, across, down), env),
          c.elbow_bend + env * (0.08 - c.elbow_bend), Vec3(0, 1, 0));
  set_arm(f.pose, kRight, mix(neutral_arm(c), dir(0.65, -0.25, -0.7), env),
          c.elbow_bend + env * (1.9 - c.elbow_bend), Vec3(-1, 0.6, 0));
  const double hips = env * (1.0 - 2.0 * down);
  f.pose.local[0] = rot_y(0.08 * a * hips);
  f.pelvis_offset = Vec3(-0.035 * a * hips, 0, -0.03 * a * hit(b));
  f.weight_left = 0.5 - 0.3 * hips;
  set_trunk(f.pose, c.lean, -0.08 * a * hips, 0.12 * env);
  set_head(f.pose, env * (0.45 * down - 0.3 * (1.0 - down)), 0, 0.3 * env);
  return f;
}

// After the last beat: arms up in a V, chin up, held.
MoveFrame finish(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double t = ramp(b, 0.0, 0.35);
  for (const Side s : {kLeft, kRight})
    set_arm(f.pose, s, mix(neutral_arm(c), dir(0.5, 0.2, 0.85), t),
            c.elbow_bend * (1.0 - t) + 0.1 * t, Vec3(-1, 0, 0));
  set_head(f.pose, -0.15 * t, 0, 0);
  f.pelvis_offset = Vec3(0, 0, -0.04 * window(b, 0.1, 0.1, 0.15));
  return f;
}

}  // namespace dancerl::corpus::moves
