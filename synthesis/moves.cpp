#include "synthesis/moves.hpp"

#include <algorithm>
#include <array>

#include "synthesis/move_helpers.hpp"

namespace dancerl::corpus {
namespace moves {

double eased(double b, std::initializer_list<Key> keys) {
  const Key* k = keys.begin();
  const size_t n = keys.size();
  if (b <= k[0].beat) return k[0].value;
  for (size_t i = 1; i < n; ++i) {
    if (b < k[i].beat) {
      const double u = (b - k[i - 1].beat) / (k[i].beat - k[i - 1].beat);
      return k[i - 1].value + (k[i].value - k[i - 1].value) * smoothstep(u);
    }
  }
  return k[n - 1].value;
}

double linear(double b, std::initializer_list<Key> keys) {
  const Key* k = keys.begin();
  const size_t n = keys.size();
  if (b <= k[0].beat) return k[0].value;
  for (size_t i = 1; i < n; ++i) {
    if (b < k[i].beat) {
      const double u = (b - k[i - 1].beat) / (k[i].beat - k[i - 1].beat);
      return k[i - 1].value + (k[i].value - k[i - 1].value) * u;
    }
  }
  return k[n - 1].value;
}

bool inside(double b, double from, double to) {
  return b >= from && b < to;
}

double lift(double b, double from, double to) {
  if (!inside(b, from, to)) return 0.0;
  return std::sin(kPi * (b - from) / (to - from));
}

double frac(double b) {
  return b - std::floor(b);
}

double hit(double b) {
  return std::sqrt(0.5 * (1.0 + std::cos(2.0 * kPi * b)));
}

double stepwise(double b) {
  return std::floor(b) + smoothstep(frac(b));
}

Stepping stepping(double b, double beats, std::initializer_list<Interval> left,
                  std::initializer_list<Interval> right) {
  Stepping s{{true, true}, 0.5};
  // The swing before b and the one after it, from either foot.
  double prev_end = 0.0, prev_value = 0.5, next_start = beats, next_value = 0.5;
  const auto scan = [&](std::initializer_list<Interval> swings, int side) {
    // While a foot swings all the weight is on the other one.
    const double value = side == kLeft ? 0.0 : 1.0;
    for (const Interval& i : swings) {
      if (inside(b, i.from, i.to)) {
        s.planted[static_cast<size_t>(side)] = false;
        s.weight_left = value;
      }
      if (i.to <= b && i.to >= prev_end) {
        prev_end = i.to;
        prev_value = value;
      }
      if (i.from > b && i.from <= next_start) {
        next_start = i.from;
        next_value = value;
      }
    }
  };
  scan(left, kLeft);
  scan(right, kRight);
  if (s.planted[0] && s.planted[1]) {
    const double u = (b - prev_end) / std::max(1e-9, next_start - prev_end);
    s.weight_left = prev_value + (next_value - prev_value) * smoothstep(u);
  }
  return s;
}

double trapezoid(double x, double r) {
  x = std::clamp(x, 0.0, 1.0);
  const double v = 1.0 / (1.0 - r);
  if (x < r) return v * x * x / (2.0 * r);
  if (x > 1.0 - r) return 1.0 - v * (1.0 - x) * (1.0 - x) / (2.0 * r);
  return v * (r / 2.0 + (x - r));
}

LegAngles neutral_leg(const MoveContext& c) {
  // Hip flexed by half the knee so the foot stays under the hip (thigh and shank are about
  // equally long), the ankle by the other half so the foot lies flat.
  // Feet a little wider than the hips (0.03 rad out), toes slightly out: the legs never
  // brush each other in the stance.
  return {0.5 * c.knee_bend, 0.03, 0.08, c.knee_bend, -0.5 * c.knee_bend};
}

void neutral_arms(Pose& pose, const MoveContext& c) {
  for (const Side side : {kLeft, kRight})
    set_arm(pose, side, dir(std::sin(c.arm_open), 0.08, -std::cos(c.arm_open)), c.elbow_bend,
            Vec3(0, 1, 0));
}

MoveFrame base_frame(const MoveContext& c) {
  MoveFrame f;
  f.pose = neutral_pose(c);
  return f;
}

}  // namespace moves

Pose neutral_pose(const MoveContext& c) {
  Pose p;
  const LegAngles leg = moves::neutral_leg(c);
  set_leg(p, kLeft, leg);
  set_leg(p, kRight, leg);
  set_trunk(p, c.lean, 0, 0);
  set_head(p, -0.5 * c.lean, 0, 0);
  moves::neutral_arms(p, c);
  return p;
}

namespace {

// Style weights in the order house, hiphop, funk, breakbeat, latin.
const std::array<MoveDef, 15> kLibrary = {{
    {"bounce", 4, moves::bounce, {1.0, 2.5, 1.0, 1.0, 1.0}, false, false},
    {"squat", 4, moves::squat, {0.5, 1.5, 0.5, 1.0, 0.3}, false, false},
    {"step_touch", 4, moves::step_touch, {2.0, 1.0, 2.0, 0.8, 1.5}, false, false},
    {"side_step", 4, moves::side_step, {2.0, 0.8, 1.5, 1.0, 1.0}, true, false},
    {"march", 4, moves::march, {1.5, 0.5, 1.0, 2.0, 0.5}, true, false},
    {"kick", 4, moves::kick, {1.0, 1.0, 1.5, 2.0, 0.5}, false, false},
    {"jump", 4, moves::jump, {1.5, 0.8, 1.0, 2.5, 0.5}, false, true},
    {"turn", 4, moves::turn, {1.0, 1.0, 1.5, 1.0, 1.5}, false, false},
    {"spin", 4, moves::spin, {1.0, 0.5, 1.5, 1.5, 1.5}, false, true},
    {"arm_wave", 4, moves::arm_wave, {0.5, 2.0, 1.0, 0.8, 0.5}, false, false},
    {"arm_pump", 4, moves::arm_pump, {2.5, 1.0, 1.0, 2.0, 0.8}, false, false},
    {"body_roll", 4, moves::body_roll, {0.5, 2.0, 1.0, 0.5, 1.5}, false, false},
    {"hip_sway", 4, moves::hip_sway, {0.8, 0.8, 1.5, 0.3, 3.0}, false, false},
    {"point", 4, moves::point, {1.0, 0.3, 2.5, 0.5, 0.8}, false, false},
    {"salsa_step", 4, moves::salsa_step, {0.3, 0.3, 0.8, 0.3, 3.0}, false, false},
}};

const MoveDef kFinish = {"finish", 4, moves::finish, {0, 0, 0, 0, 0}, false, false};

}  // namespace

std::span<const MoveDef> move_library() {
  return kLibrary;
}
const MoveDef& finish_move() {
  return kFinish;
}

int find_move(std::string_view name) {
  for (size_t i = 0; i < kLibrary.size(); ++i)
    if (kLibrary[i].name == name) return static_cast<int>(i);
  return -1;
}

MoveFrame evaluate_move(const MoveDef& move, double beat, const MoveContext& context,
                        bool mirrored) {
  MoveFrame f = move.function(std::clamp(beat, 0.0, static_cast<double>(move.beats)), context);
  if (!mirrored) return f;
  f.pose = mirror(f.pose);
  f.pelvis_offset.x() = -f.pelvis_offset.x();
  std::swap(f.planted[0], f.planted[1]);
  f.weight_left = 1.0 - f.weight_left;
  f.heading_delta = -f.heading_delta;
  f.flight_velocity.x() = -f.flight_velocity.x();
  return f;
}

}  // namespace dancerl::corpus
