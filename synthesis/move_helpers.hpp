#pragma once
// Helpers shared by the move definitions (moves_*.cpp); not part of the public API.

#include <cmath>
#include <initializer_list>
#include <numbers>

#include "synthesis/moves.hpp"

namespace dancerl::corpus::moves {

constexpr double kPi = std::numbers::pi;

// Piecewise interpolation through keys (beat, value), eased between neighbours and held
// before the first and after the last.
struct Key {
  double beat;
  double value;
};
double eased(double b, std::initializer_list<Key> keys);
double linear(double b, std::initializer_list<Key> keys);

// 0 outside [from, to), sin(pi u) inside: the lift of a foot during a swing.
double lift(double b, double from, double to);
bool inside(double b, double from, double to);
double frac(double b);
// A beat "hit": 1 on the beat and held around it, 0 half-way between with a quick turn,
// sqrt((1 + cos 2 pi x) / 2). Motion built on it is slow on the beats and fast between,
// so the body's kinematic beats (speed minima) fall on the music's beats.
double hit(double b);
// Beats counted so that they pause on every beat: floor(b) + smoothstep(frac(b)).
double stepwise(double b);

inline Vec3 dir(double lateral, double forward, double up) {
  return Vec3(lateral, forward, up).normalized();
}
inline Vec3 mix(const Vec3& a, const Vec3& b, double t) {
  return (1.0 - t) * a + t * b;
}
inline double lerp(double a, double b, double t) {
  return a + (b - a) * t;
}

// Which feet carry weight while the feet swing in the given intervals (beats), and the
// weight moving from the foot about to lift to the other one in between, eased over each
// double-support phase (0.5 at the move's start and end).
struct Interval {
  double from;
  double to;
};
struct Stepping {
  std::array<bool, 2> planted;
  double weight_left;
};
Stepping stepping(double b, double beats, std::initializer_list<Interval> left,
                  std::initializer_list<Interval> right);
// Position in [0, 1] along a trapezoidal velocity profile over x in [0, 1] (ramps of
// length r at both ends): a turn that starts and stops smoothly at a near-constant rate.
double trapezoid(double x, double r);

// The neutral frame of a move: stance pose, both feet planted, weight centred.
MoveFrame base_frame(const MoveContext& c);
// The neutral leg of the dancer, to add a move's angles to.
LegAngles neutral_leg(const MoveContext& c);
// Sets both arms to the neutral carriage of the dancer.
void neutral_arms(Pose& pose, const MoveContext& c);

// Moves of moves_steps.cpp (travelling, stepping, jumping, turning).
MoveFrame step_touch(double b, const MoveContext& c);
MoveFrame side_step(double b, const MoveContext& c);
MoveFrame march(double b, const MoveContext& c);
MoveFrame kick(double b, const MoveContext& c);
MoveFrame jump(double b, const MoveContext& c);
MoveFrame turn(double b, const MoveContext& c);
MoveFrame spin(double b, const MoveContext& c);
MoveFrame salsa_step(double b, const MoveContext& c);
// Moves of moves_grooves.cpp (in place, both feet on the floor).
MoveFrame bounce(double b, const MoveContext& c);
MoveFrame squat(double b, const MoveContext& c);
MoveFrame arm_wave(double b, const MoveContext& c);
MoveFrame arm_pump(double b, const MoveContext& c);
MoveFrame body_roll(double b, const MoveContext& c);
MoveFrame hip_sway(double b, const MoveContext& c);
MoveFrame point(double b, const MoveContext& c);
MoveFrame finish(double b, const MoveContext& c);

}  // namespace dancerl::corpus::moves
