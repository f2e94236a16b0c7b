#pragma once
// The library of beat-synchronous moves. A move is a function of its beat phase b (beats
// since it started, in [0, beats]) that gives the body's joint rotations, a pelvis offset,
// which feet carry weight, and the heading it has turned by; the grounding (grounding.hpp)
// turns that into a motion on the floor. Every move starts and ends standing on both feet
// near the dancer's neutral stance, so any move can follow any other.
//
// Moves are written leading with the left side (a side step travels to the left, a turn
// turns left); `mirrored` gives the other side.

#include <array>
#include <span>
#include <string_view>

#include "synthesis/pose.hpp"
#include "synthesis/style.hpp"

namespace dancerl::corpus {

struct MoveContext {
  double amplitude = 1.0;  // scales angles and displacements of the move (0.6 .. 1.4)
  double beat_s = 0.5;     // seconds per beat (a jump's flight lasts a time, not a phase)
  int variant = 0;         // a move's variations (arms, flight shape ...), any int
  int travel = 0;          // march / jump: +1 forwards, -1 backwards, 0 in place
  // The dancer's carriage (its neutral stance).
  double knee_bend = 0.15;  // rad
  double elbow_bend = 0.4;  // rad
  double arm_open = 0.2;    // rad away from the body
  double lean = 0.03;       // rad, trunk forwards
};

struct MoveFrame {
  Pose pose;                                   // joint 0: the pelvis's tilt relative to the heading
  Vec3 pelvis_offset = Vec3::Zero();           // dancer frame (x left, y back, z up), m
  std::array<bool, 2> planted = {true, true};  // left, right
  double weight_left = 0.5;
  bool airborne = false;
  double heading_delta = 0;             // rad turned since the move started (+ = left)
  Vec2 flight_velocity = Vec2::Zero();  // dancer frame, m/s, while airborne
};

using MoveFunction = MoveFrame (*)(double beat, const MoveContext& context);

struct MoveDef {
  std::string_view name;
  int beats;
  MoveFunction function;
  std::array<double, kNumStyles> style_weight;  // how often each style picks it
  bool travels;       // moves the dancer over the floor (direction chosen by mirroring)
  bool leaves_floor;  // has a flight phase
};

// The moves a choreography picks from (at least 12), in a fixed order.
std::span<const MoveDef> move_library();
// The finishing pose after the last beat (not in the library).
const MoveDef& finish_move();
int find_move(std::string_view name);  // index in move_library(), -1 when unknown

// The dancer's neutral stance.
Pose neutral_pose(const MoveContext& context);

// Evaluates a move at phase `beat` (clamped to [0, beats]), mirrored if asked.
MoveFrame evaluate_move(const MoveDef& move, double beat, const MoveContext& context,
                        bool mirrored);

}  // namespace dancerl::corpus
