// Moves that step, travel, kick, jump and turn. Feet land on the beats (or half beats),
// where the motion's accents belong.

#include <algorithm>
#include <cmath>

#include "synthesis/move_helpers.hpp"

namespace dancerl::corpus::moves {
namespace {

// A swing's lift added to a leg: the knee rises with the thigh, toes pointing a little.
void add_lift(LegAngles& leg, double lift_amount, double knee_gain, double amplitude) {
  leg.flex += 0.5 * knee_gain * amplitude * lift_amount;
  leg.knee += knee_gain * amplitude * lift_amount;
  leg.ankle += 0.25 * lift_amount;
}

void set_legs(Pose& pose, const LegAngles& left, const LegAngles& right) {
  set_leg(pose, kLeft, left);
  set_leg(pose, kRight, right);
}

void apply(MoveFrame& f, const Stepping& s) {
  f.planted = s.planted;
  f.weight_left = s.weight_left;
}

}  // namespace

// Step out to the left (beat 1), weight across, close the right foot with a touch and a
// clap (beat 2); the same to the right (beats 3, 4). No net travel.
MoveFrame step_touch(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double out = 0.17 * a;
  const double touch = 0.0;  // the touching foot closes to its stance width
  const double al =
      eased(b, {{0.5, 0}, {0.98, out}, {1.0, out}, {1.45, 0}, {3.5, 0}, {3.9, -touch}});
  const double ar = eased(b, {{1.0, 0},
                              {1.45, out},
                              {1.5, out},
                              {1.98, -touch},
                              {2.5, -touch},
                              {2.98, out},
                              {3.0, out},
                              {3.45, 0}});
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  l.abduct += al;
  r.abduct += ar;
  add_lift(l, lift(b, 0.5, 0.98) + lift(b, 3.5, 3.9), 0.6, a);
  add_lift(r, lift(b, 1.5, 1.98) + lift(b, 2.5, 2.98), 0.6, a);
  set_legs(f.pose, l, r);
  apply(f, stepping(b, 4, {{0.5, 0.98}, {3.5, 3.9}}, {{1.5, 1.98}, {2.5, 2.98}}));
  const double side = 2.0 * f.weight_left - 1.0;
  f.pelvis_offset = Vec3(0.035 * a * side, 0, -0.03 * a * hit(b));
  const double clap = std::max(window(b, 1.95, 2.05, 0.35), window(b, 3.9, 4.1, 0.35));
  for (const Side s : {kLeft, kRight}) {
    const double swing = 0.25 * side * side_sign(s);  // both arms lean towards the step
    set_arm(f.pose, s, mix(dir(0.55 + swing, 0.25, -0.8), dir(-0.05, 1.0, -0.1), clap),
            0.5 + 1.0 * clap, Vec3(-1, 0.3, 0.3));
  }
  set_trunk(f.pose, c.lean + 0.05 * clap, -0.05 * side, 0.08 * side);
  set_head(f.pose, 0.12 * hit(b), 0, 0.15 * side);
  return f;
}

// Step to the left and close, twice: the dancer travels ~0.3 m to the left.
MoveFrame side_step(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double out = 0.19 * a;
  const double al = eased(
      b,
      {{0.5, 0}, {0.98, out}, {1.0, out}, {1.45, 0}, {2.5, 0}, {2.98, out}, {3.0, out}, {3.45, 0}});
  const double ar = eased(
      b,
      {{1.0, 0}, {1.45, out}, {1.5, out}, {1.98, 0}, {3.0, 0}, {3.45, out}, {3.5, out}, {3.9, 0}});
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  l.abduct += al;
  r.abduct += ar;
  add_lift(l, lift(b, 0.5, 0.98) + lift(b, 2.5, 2.98), 0.55, a);
  add_lift(r, lift(b, 1.5, 1.98) + lift(b, 3.5, 3.9), 0.55, a);
  set_legs(f.pose, l, r);
  apply(f, stepping(b, 4, {{0.5, 0.98}, {2.5, 2.98}}, {{1.5, 1.98}, {3.5, 3.9}}));
  const double beat_accent = hit(b);
  f.pelvis_offset = Vec3(0.03 * a * (2.0 * f.weight_left - 1.0), 0, -0.035 * a * beat_accent);
  switch (((c.variant % 3) + 3) % 3) {
    case 0:  // arms pump forwards on every beat
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, mix(dir(0.3, 0.3, -0.9), dir(0.15, 1.0, 0.1), beat_accent),
                1.5 - 0.9 * beat_accent, Vec3(0, 0, 1));
      break;
    case 1: {  // arms open to the travelling side
      const double open =
          eased(b, {{0.5, 0}, {1.0, 1}, {1.5, 0.3}, {2.5, 0.3}, {3.0, 1}, {3.5, 0.2}});
      set_arm(f.pose, kLeft, mix(dir(0.4, 0.2, -0.9), dir(1.0, 0.2, 0.1), open), 0.3,
              Vec3(0, 1, 0));
      set_arm(f.pose, kRight, dir(0.35, 0.4, -0.8), 0.9 + 0.4 * open, Vec3(-1, 0.5, 0.5));
      break;
    }
    default: {  // claps when the feet close
      const double clap = std::max(window(b, 1.95, 2.05, 0.3), window(b, 3.9, 4.1, 0.3));
      for (const Side s : {kLeft, kRight})
        set_arm(f.pose, s, mix(dir(0.5, 0.2, -0.8), dir(-0.05, 1.0, -0.05), clap), 0.5 + clap,
                Vec3(-1, 0.3, 0.3));
    }
  }
  set_trunk(f.pose, c.lean, 0.04 * (2.0 * f.weight_left - 1.0), 0);
  set_head(f.pose, 0.1 * beat_accent, 0, 0.25);
  return f;
}

// Knees up, a step on every beat, arms swinging opposite; in place or walking forwards
// (travel +1) or backwards (-1) ~0.2 m a step.
MoveFrame march(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double s = 0.2 * c.travel * a;  // hip flexion of the stride
  const double high = (c.variant % 2 == 0) ? 1.1 : 0.7;
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  l.flex += eased(b, {{0.2, 0}, {0.98, s}}) + linear(b, {{0.98, 0}, {2.2, -2 * s}}) +
            eased(b, {{2.2, 0}, {2.98, 2 * s}}) + linear(b, {{2.98, 0}, {4.0, -s}});
  r.flex += linear(b, {{0.0, 0}, {1.2, -s}}) + eased(b, {{1.2, 0}, {1.98, 2 * s}}) +
            linear(b, {{1.98, 0}, {3.2, -2 * s}}) + eased(b, {{3.2, 0}, {3.9, s}});
  const double lift_l = lift(b, 0.2, 0.98) + lift(b, 2.2, 2.98);
  const double lift_r = lift(b, 1.2, 1.98) + lift(b, 3.2, 3.9);
  add_lift(l, lift_l, high, a);
  add_lift(r, lift_r, high, a);
  set_legs(f.pose, l, r);
  apply(f, stepping(b, 4, {{0.2, 0.98}, {2.2, 2.98}}, {{1.2, 1.98}, {3.2, 3.9}}));
  f.pelvis_offset = Vec3(0.025 * a * (2.0 * f.weight_left - 1.0), 0, 0);
  const double arm_swing = 0.6 * a * (lift_r - lift_l);  // left arm forwards with the right knee
  set_arm(f.pose, kLeft, dir(0.2, arm_swing, -1.0), 1.3, Vec3(0, 1, 0.3));
  set_arm(f.pose, kRight, dir(0.2, -arm_swing, -1.0), 1.3, Vec3(0, 1, 0.3));
  set_trunk(f.pose, c.lean, 0, 0.12 * (lift_l - lift_r));
  set_head(f.pose, 0.08 * hit(b), 0, 0);
  return f;
}

// A front kick with the left leg on beat 1, with the right on beat 3, arms out for balance.
MoveFrame kick(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const LegAngles n = neutral_leg(c);
  const auto kick_leg = [&](double t0) {
    LegAngles leg = n;  // chamber, extend on the beat, re-chamber, put down
    const double hi = std::min(1.35, 1.2 * a);
    leg.flex = eased(
        b, {{t0, n.flex}, {t0 + 0.4, 0.9}, {t0 + 0.7, hi}, {t0 + 1.05, 0.9}, {t0 + 1.6, n.flex}});
    leg.knee = eased(
        b, {{t0, n.knee}, {t0 + 0.4, 1.7}, {t0 + 0.7, 0.08}, {t0 + 1.05, 1.6}, {t0 + 1.6, n.knee}});
    leg.ankle = eased(
        b,
        {{t0, n.ankle}, {t0 + 0.4, 0.2}, {t0 + 0.7, 0.55}, {t0 + 1.05, 0.2}, {t0 + 1.6, n.ankle}});
    return leg;
  };
  const bool left_kicks = b < 2.0;
  LegAngles l = left_kicks ? kick_leg(0.3) : n;
  LegAngles r = left_kicks ? n : kick_leg(2.3);
  set_legs(f.pose, l, r);
  apply(f, stepping(b, 4, {{0.3, 1.9}}, {{2.3, 3.9}}));
  const double extend = window(b, 1.0, 1.0, 0.35) + window(b, 3.0, 3.0, 0.35);
  f.pelvis_offset = Vec3(0.05 * (2.0 * f.weight_left - 1.0), 0.03 * extend, -0.03);
  for (const Side s : {kLeft, kRight}) {
    if (c.variant % 2 == 0) {
      set_arm(f.pose, s, mix(dir(0.4, 0.3, -0.85), dir(1.0, 0.2, 0.05), extend), 0.9 - 0.5 * extend,
              Vec3(0, 1, 0));
    } else {  // the arm opposite the kicking leg punches forwards
      const bool punch = (s == kRight) == left_kicks;
      set_arm(f.pose, s,
              punch ? mix(dir(0.3, 0.5, -0.6), dir(0.05, 1.0, 0.15), extend) : dir(0.4, 0.2, -0.6),
              punch ? 1.9 - 1.8 * extend : 1.9, Vec3(-0.3, 0, 1));
    }
  }
  set_trunk(f.pose, c.lean - 0.18 * extend, 0, 0);
  set_head(f.pose, 0.1 * extend, 0, 0);
  return f;
}

// Gather on beat 1, crouch, jump and land on beat 3 (flight ~0.3 s), absorb, then bounce
// on beats 3 and 4. Variants: straight, tucked, star; variant 3 turns half round in the air.
MoveFrame jump(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  constexpr double kLand = 2.0;
  const double flight_s = std::clamp(0.32 * a, 0.26, 0.4);
  const double t_off = kLand - std::min(0.8, flight_s / c.beat_s);
  const double push = std::min(0.35, 0.12 / c.beat_s);
  const double crouch = ramp(b, 0.6, t_off - push) * (1.0 - ramp(b, t_off - push, t_off));
  const double absorb = ramp(b, kLand, kLand + 0.1) * (1.0 - ramp(b, kLand + 0.25, kLand + 0.85));
  const double air = window(b, t_off + 0.05, kLand - 0.05, 0.12);
  const double up = ramp(b, t_off - push, t_off + 0.1) * (1.0 - ramp(b, kLand, kLand + 0.5));
  const double groove = ramp(b, 2.6, 3.0) * (1.0 - ramp(b, 3.6, 4.0));
  const int variant = ((c.variant % 4) + 4) % 4;
  f.airborne = inside(b, t_off, kLand);
  if (f.airborne) f.planted = {false, false};
  f.pelvis_offset = Vec3(0, 0.04 * crouch + 0.03 * absorb,
                         -0.13 * a * crouch - 0.09 * a * absorb - 0.035 * a * groove * hit(b) -
                             0.02 * (1.0 - ramp(b, 0.4, 0.8)) * hit(b));
  f.flight_velocity = Vec2(0, -0.35 * c.travel);
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  for (LegAngles* leg : {&l, &r}) {
    leg->ankle += 0.5 * ramp(b, t_off - push, t_off) * (1.0 - ramp(b, t_off + 0.1, kLand - 0.02));
    if (variant == 1) {  // tuck
      leg->flex += 0.7 * air;
      leg->knee += 1.2 * air;
    } else if (variant == 2) {  // star
      leg->abduct += 0.3 * air;
    }
  }
  set_legs(f.pose, l, r);
  if (variant == 3) f.heading_delta = kPi * ramp(b, t_off, kLand);
  const Vec3 rest = dir(std::sin(c.arm_open), 0.08, -std::cos(c.arm_open));
  const Vec3 back = dir(0.2, -0.6, -0.8), land = dir(0.3, 0.7, -0.4);
  const Vec3 high = variant == 2 ? dir(0.9, 0.1, 0.6) : dir(0.35, 0.35, 0.85);
  for (const Side s : {kLeft, kRight}) {
    Vec3 d = mix(rest, back, crouch);
    d = mix(d, high, up);
    d = mix(d, land, absorb * (1.0 - up));
    set_arm(f.pose, s, d, lerp(c.elbow_bend, 0.3 + 0.4 * absorb, std::max({crouch, up, absorb})),
            Vec3(0, 1, 0));
  }
  set_trunk(f.pose, c.lean + 0.35 * crouch + 0.25 * absorb, 0, 0);
  set_head(f.pose, -0.25 * crouch - 0.15 * absorb + 0.1 * groove * hit(b), 0, 0);
  return f;
}

namespace {

// Rate of trapezoid(x, r) per unit x.
double trapezoid_rate(double x, double r) {
  if (x <= 0.0 || x >= 1.0) return 0.0;
  const double v = 1.0 / (1.0 - r);
  if (x < r) return v * x / r;
  if (x > 1.0 - r) return v * (1.0 - x) / r;
  return v;
}

}  // namespace

// A full turn to the left in eight half-beat steps over four beats. The pelvis turns at a
// near-constant rate; each foot lands turned ahead by half of what the pelvis turns while
// it stands, so a planted foot is never more than ~35 degrees off the hips.
MoveFrame turn(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  constexpr double kStart = 0.05, kEnd = 3.9, kRamp = 0.15, kStance = 0.6;
  const double span = kEnd - kStart;
  const double x = (b - kStart) / span;
  f.heading_delta = 2.0 * kPi * trapezoid(x, kRamp);
  const double rate = 2.0 * kPi * trapezoid_rate(x, kRamp) / span;  // rad per beat
  const double lead = 0.5 * kStance * rate;
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  double lift_l = 0, lift_r = 0;
  for (int k = 0; k < 4; ++k) {
    lift_l += lift(b, k + 0.05, k + 0.45);
    lift_r += lift(b, k + 0.55, std::min(k + 0.95, kEnd));
  }
  add_lift(l, lift_l, 0.5, a);
  add_lift(r, lift_r, 0.5, a);
  // The landing foot turns (about its shank, so the lifted leg does not swing sideways);
  // the hip takes the turn up once it is planted.
  l.foot_out += lead;  // the left foot turns left: outwards
  r.foot_out -= lead;  // the right foot turns left: inwards
  l.abduct += 0.06;    // a wider base while turning keeps the knees apart
  r.abduct += 0.06;
  set_legs(f.pose, l, r);
  apply(f, stepping(b, 4, {{0.05, 0.45}, {1.05, 1.45}, {2.05, 2.45}, {3.05, 3.45}},
                    {{0.55, 0.95}, {1.55, 1.95}, {2.55, 2.95}, {3.55, kEnd}}));
  f.pelvis_offset = Vec3(0.02 * (2.0 * f.weight_left - 1.0), 0, -0.02);
  if (c.variant % 2 == 0) {  // arms rounded in front
    for (const Side s : {kLeft, kRight})
      set_arm(f.pose, s, dir(0.45, 0.75, -0.3), 1.1, Vec3(-1, 0, 0));
  } else {  // the left arm up, the right one rounded
    set_arm(f.pose, kLeft, dir(0.3, 0.1, 0.95), 0.35, Vec3(-1, 0, 0));
    set_arm(f.pose, kRight, dir(0.45, 0.75, -0.3), 1.1, Vec3(-1, 0, 0));
  }
  set_trunk(f.pose, c.lean, 0, 0);
  set_head(f.pose, 0, 0, 0.25 * std::min(1.0, rate / 2.0));  // the head looks ahead
  return f;
}

// Spin: two hop half-turns landing on beats 1 and 2 (arms hugged in for speed), then the
// arms open up and out over beats 3 and 4.
MoveFrame spin(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double flight_s = std::clamp(0.26 * a, 0.22, 0.3);
  const double t_off = 1.0 - std::min(0.6, flight_s / c.beat_s);
  const double push = std::min(0.5 * t_off, 0.1 / c.beat_s);
  double crouch = 0, turned = 0, hug = 0;
  for (int k = 0; k < 2; ++k) {
    const double u = b - k;
    crouch += ramp(u, 0.0, t_off - push) * (1.0 - ramp(u, t_off - push, t_off));
    turned += ramp(u, t_off, 1.0);
    if (inside(u, t_off, 1.0)) f.airborne = true;
  }
  hug = ramp(b, 0.0, 0.4) * (1.0 - ramp(b, 2.0, 2.5));
  const double absorb = ramp(b, 2.0, 2.1) * (1.0 - ramp(b, 2.3, 2.9));
  const double open = ramp(b, 2.2, 2.8) * (1.0 - ramp(b, 3.4, 3.95));
  if (f.airborne) f.planted = {false, false};
  f.heading_delta = kPi * turned;
  f.pelvis_offset = Vec3(0, 0.03 * crouch, -0.08 * a * crouch - 0.07 * a * absorb);
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  for (LegAngles* leg : {&l, &r}) leg->ankle += 0.4 * f.airborne;
  set_legs(f.pose, l, r);
  for (const Side s : {kLeft, kRight}) {
    Vec3 d = mix(dir(std::sin(c.arm_open), 0.08, -std::cos(c.arm_open)), dir(0.45, 0.6, -0.4), hug);
    d = mix(d, dir(0.7, 0.25, 0.65), open);
    set_arm(f.pose, s, d, lerp(lerp(c.elbow_bend, 1.6, hug), 0.15, open),
            mix(Vec3(0, 1, 0), Vec3(-1, 0.4, 0.2), hug));
  }
  set_trunk(f.pose, c.lean + 0.15 * crouch + 0.15 * absorb, 0, 0);
  set_head(f.pose, -0.2 * open, 0, 0);
  return f;
}

// Salsa basic: the left foot breaks forwards (beat 1), the weight rocks back onto the
// right (beat 2), the left closes (beat 3), hold (beat 4); hips swing over the weighted
// leg, arms bent at the waist.
MoveFrame salsa_step(double b, const MoveContext& c) {
  MoveFrame f = base_frame(c);
  const double a = c.amplitude;
  const double reach = 0.4 * a;
  LegAngles l = neutral_leg(c), r = neutral_leg(c);
  l.flex += eased(b, {{0.5, 0},
                      {0.98, reach},
                      {1.0, reach},
                      {1.4, 0.4 * reach},
                      {1.5, 0.4 * reach},
                      {1.95, reach},
                      {2.5, reach},
                      {2.98, 0}});
  r.flex += eased(b, {{1.0, 0}, {1.4, -0.6 * reach}, {1.5, -0.6 * reach}, {1.95, 0}});
  add_lift(l, lift(b, 0.5, 0.98) + lift(b, 2.5, 2.98), 0.45, a);
  set_legs(f.pose, l, r);
  f.planted = {!inside(b, 0.5, 0.98) && !inside(b, 2.5, 2.98), true};
  f.weight_left = eased(b, {{0, 0.5},
                            {0.45, 0},
                            {0.98, 0},
                            {1.3, 0.9},
                            {1.5, 0.9},
                            {1.9, 0.05},
                            {2.45, 0},
                            {2.98, 0},
                            {3.5, 0.5}});
  const double side = 2.0 * f.weight_left - 1.0;
  const double hips = side + 0.4 * std::sin(kPi * b) * ramp(b, 3.0, 3.2);
  f.pose.local[0] = rot_y(-0.1 * a * hips);  // the weighted side's hip rises
  f.pelvis_offset = Vec3(0.045 * a * hips, 0, -0.02 * hit(b));
  for (const Side s : {kLeft, kRight}) {
    const double swing = 0.2 * hips * side_sign(s);
    set_arm(f.pose, s, dir(0.35, 0.25 + swing, -0.9), 1.6, Vec3(-0.3, 1, 0.2));
  }
  set_trunk(f.pose, c.lean, 0.1 * a * hips, -0.08 * hips);
  set_head(f.pose, 0, -0.04 * hips, 0.1 * hips);
  return f;
}

}  // namespace dancerl::corpus::moves
