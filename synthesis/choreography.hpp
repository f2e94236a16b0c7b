#pragma once
// Choreography: a dancer's profile (carriage, amplitude, timing, taste in moves) and the
// dance it makes to a track — moves picked one after another on the beat grid, timed with
// the dancer's lag and swing, blended into each other, and grounded block by block.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/motion/skeleton.hpp"
#include "synthesis/grounding.hpp"
#include "synthesis/moves.hpp"
#include "synthesis/music_synth.hpp"

namespace dancerl::corpus {

struct DancerProfile {
  std::string id;                    // "d0" ...
  double amplitude = 1.0;            // scales every move
  double timing_offset_beats = 0.0;  // > 0: behind the beat
  double swing = 0.0;                // delay of the off-beat, beats
  double mirror_bias = 0.5;          // probability a move is done to the right
  double repeat_probability = 0.4;   // a move done again, mirrored
  int transition_frames = 5;         // blend (slerp) between moves
  MoveContext carriage;              // knee, elbow, arm opening, lean of the stance
  std::vector<double> preference;    // per move of move_library()
};

// Dancer `index` of the corpus's pool.
DancerProfile make_dancer(uint64_t corpus_seed, int index);

struct MoveLabel {
  std::string name;
  int start_frame = 0;
  int end_frame = 0;  // exclusive
  bool mirrored = false;
};

struct FrameRange {
  int start = 0;
  int end = 0;  // exclusive
};

struct DanceRequest {
  TrackSpec track;
  DancerProfile dancer;
  uint64_t seed = 0;  // this clip's stream
  double fps = 30.0;
  std::vector<FrameRange> no_flight;  // no jump may overlap these frames
  std::vector<SkateWindow> skate;     // foot-skating artifact windows
};

struct Dance {
  std::vector<Pose> poses;  // (frames) grounded local rotations
  std::vector<Vec3> roots;  // (frames) pelvis positions
  std::vector<std::array<bool, 2>> planted;
  std::vector<bool> airborne;
  std::vector<MoveLabel> moves;
  double fps = 30.0;
  double max_plant_yaw_error = 0;  // Grounder::max_plant_yaw_error
  int frames() const { return static_cast<int>(poses.size()); }
};

// The whole track's dance: floor(duration * fps) frames.
Dance synthesize_dance(const DanceRequest& request, const motion::Skeleton& skeleton);

}  // namespace dancerl::corpus
