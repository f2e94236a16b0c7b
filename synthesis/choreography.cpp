#include "synthesis/choreography.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "synthesis/clearance.hpp"
#include "synthesis/smoothing.hpp"
#include "synthesis/rng.hpp"

namespace dancerl::corpus {
namespace {

constexpr double kPi = std::numbers::pi;
// The fastest a joint of the upper body turns relative to its parent: 8 rad/s, a 90 degree
// arm swing in 0.2 s. Before this cap, 3 % of the clean frames had a joint faster than
// 10 m/s (a hand flipping 1 m in one frame), which no bounded controller can track.
constexpr double kMaxTurnRate = 8.0;  // rad/s
constexpr int kUpperBodyJoints[] = {motion::kSpine1,      motion::kSpine2,      motion::kSpine3,
                                    motion::kNeck,        motion::kLeftCollar,  motion::kRightCollar,
                                    motion::kHead,        motion::kLeftShoulder, motion::kRightShoulder,
                                    motion::kLeftElbow,   motion::kRightElbow,  motion::kLeftWrist,
                                    motion::kRightWrist,  motion::kLeftHand,    motion::kRightHand};

// The dancer's timing: a lag behind the beat and a swung off-beat (the half-beat point
// comes `swing` beats late; x - s sin^2(pi x) is smooth and monotone for s < 1/pi).
// The lag fades out over the move's last half beat, so every move ends in its own slot.
double dancer_phase(double beats_since_start, double move_beats, const DancerProfile& d) {
  const double lag =
      d.timing_offset_beats * (1.0 - ramp(beats_since_start, move_beats - 0.6, move_beats - 0.1));
  const double b = beats_since_start - lag;
  const double whole = std::floor(b);
  const double x = b - whole;
  const double s = std::sin(kPi * x);
  return whole + x - d.swing * s * s;
}

struct Slot {
  const MoveDef* move = nullptr;
  int start_beat = 0;
  bool mirrored = false;
  MoveContext context;
};

bool overlaps(std::span<const FrameRange> ranges, int a, int b) {
  for (const FrameRange& r : ranges)
    if (a < r.end && r.start < b) return true;
  return false;
}

}  // namespace

DancerProfile make_dancer(uint64_t corpus_seed, int index) {
  Rng rng = Rng::derive(corpus_seed, "dancer", static_cast<uint64_t>(index));
  DancerProfile d;
  char id[16];  // (snprintf: "d" + std::to_string trips a g++ 12 -Wrestrict false positive)
  std::snprintf(id, sizeof id, "d%d", index);
  d.id = id;
  d.amplitude = rng.uniform(0.8, 1.2);
  d.timing_offset_beats = rng.uniform(-0.04, 0.08);
  d.swing = rng.uniform(0.0, 0.08);
  d.mirror_bias = rng.uniform(0.35, 0.65);
  d.repeat_probability = rng.uniform(0.25, 0.55);
  d.transition_frames = rng.uniform_int(4, 7);
  d.carriage.knee_bend = rng.uniform(0.08, 0.25);
  d.carriage.elbow_bend = rng.uniform(0.2, 0.6);
  d.carriage.arm_open = rng.uniform(0.12, 0.3);
  d.carriage.lean = rng.uniform(0.0, 0.08);
  for (size_t m = 0; m < move_library().size(); ++m) d.preference.push_back(rng.uniform(0.4, 1.6));
  return d;
}

namespace {

// An arm's frame flips where its direction meets the twist hint, blends snap at move
// changes: cap how fast the upper body's joints turn (before clearance, and again after
// it, whose per-frame arm IK can jump between neighbouring frames). The legs are left
// alone: grounding pins their feet.
void smooth_and_clear_arms(Dance& dance, const motion::Skeleton& skeleton, double fps) {
  limit_turn_rates(dance.poses, kUpperBodyJoints, kMaxTurnRate / fps);
  // Blends of arm poses can cross the arms or put a hand into the body: push them out.
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t f = 0; f < dance.poses.size(); ++f)
      separate_arms(dance.poses[f], dance.roots[f], skeleton);
    if (pass == 0) limit_turn_rates(dance.poses, kUpperBodyJoints, kMaxTurnRate / fps);
  }
}

}  // namespace

Dance synthesize_dance(const DanceRequest& request, const motion::Skeleton& skeleton) {
  const TrackSpec& track = request.track;
  const DancerProfile& dancer = request.dancer;
  Rng rng(request.seed);
  const std::span<const MoveDef> library = move_library();
  const double beat_s = 60.0 / track.bpm;
  const int music_beats = 4 * track.bars;  // the final hit is beat music_beats
  const int total_frames = static_cast<int>(std::floor(track.duration_s * request.fps));
  const auto beat_at = [&](int frame) {
    return (frame / request.fps - track.first_beat_s) / beat_s;
  };
  // First frame at or after beat position `beat`.
  const auto frame_of = [&](double beat) {
    int f = static_cast<int>(std::ceil((track.first_beat_s + beat * beat_s) * request.fps - 1e-9));
    return std::clamp(f, 0, total_frames);
  };

  GroundingConfig config;
  config.fps = request.fps;
  config.start_xy = Vec2(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
  config.skate = request.skate;
  Grounder grounder(skeleton, config);
  double heading = rng.uniform(-0.2, 0.2);

  Dance dance;
  dance.fps = request.fps;
  std::vector<int> history;  // indices of the moves done
  Slot previous;
  int frame = 0;

  const auto run_slot = [&](const Slot& slot, int end_frame) {
    std::vector<FrameIntent> block;
    const MoveDef& move = *slot.move;
    MoveFrame prev_end;
    if (previous.move != nullptr)
      prev_end =
          evaluate_move(*previous.move, previous.move->beats, previous.context, previous.mirrored);
    for (int f = frame; f < end_frame; ++f) {
      const double b = move.name == "finish"
                           ? beat_at(f) - slot.start_beat
                           : dancer_phase(beat_at(f) - slot.start_beat, move.beats, dancer);
      MoveFrame m = evaluate_move(move, b, slot.context, slot.mirrored);
      FrameIntent in;
      const int since = f - frame;
      if (previous.move != nullptr && since < dancer.transition_frames) {
        const double t = smoothstep(double(since + 1) / (dancer.transition_frames + 1));
        in.pose = blend(prev_end.pose, m.pose, t);
        in.pelvis_offset = (1.0 - t) * prev_end.pelvis_offset + t * m.pelvis_offset;
        in.weight_left = (1.0 - t) * prev_end.weight_left + t * m.weight_left;
      } else {
        in.pose = m.pose;
        in.pelvis_offset = m.pelvis_offset;
        in.weight_left = m.weight_left;
      }
      in.heading = heading + m.heading_delta;
      in.planted = m.planted;
      in.airborne = m.airborne;
      in.flight_velocity = m.flight_velocity;
      block.push_back(in);
    }
    grounder.add_block(std::move(block));
    dance.moves.push_back({std::string(move.name), frame, end_frame, slot.mirrored});
    heading += evaluate_move(move, move.beats, slot.context, slot.mirrored).heading_delta;
    frame = end_frame;
    previous = slot;
  };

  for (int start = 0; start < music_beats;) {
    const int remaining = music_beats - start;
    const Vec2 pos = grounder.position_xy();
    const Vec2 left(std::cos(heading), std::sin(heading));      // the dancer's +x in the world
    const Vec2 forward(std::sin(heading), -std::cos(heading));  // the dancer's -y
    const bool facing_away = std::abs(std::remainder(heading, 2.0 * kPi)) > 1.6;

    // Pick the move: style x dancer taste, no immediate repeats unless chosen as a repeat.
    int chosen = -1;
    bool repeat = false;
    if (!history.empty() && rng.chance(dancer.repeat_probability)) {
      const int last = history.back();
      const bool twice = history.size() >= 2 && history[history.size() - 2] == last;
      if (!twice && library[static_cast<size_t>(last)].beats <= remaining) {
        chosen = last;
        repeat = true;
      }
    }
    const bool no_flight = overlaps(request.no_flight, frame, frame_of(start + 4) + 1);
    if (chosen >= 0 && library[static_cast<size_t>(chosen)].leaves_floor && no_flight) chosen = -1;
    if (chosen < 0) {
      std::vector<double> weights;
      for (size_t m = 0; m < library.size(); ++m) {
        const MoveDef& def = library[m];
        double w = def.style_weight[static_cast<size_t>(track.style)] * dancer.preference[m];
        if (def.beats > remaining || (def.leaves_floor && no_flight)) w = 0;
        if (!history.empty() && history.back() == static_cast<int>(m)) w *= 0.2;
        if (history.size() >= 2 && history[history.size() - 2] == static_cast<int>(m)) w *= 0.6;
        if (def.leaves_floor && facing_away) w *= 4.0;
        weights.push_back(w);
      }
      chosen = rng.weighted(weights);
    }
    const MoveDef& def = library[static_cast<size_t>(chosen)];
    Slot slot;
    slot.move = &def;
    slot.start_beat = start;
    slot.context = dancer.carriage;
    slot.context.beat_s = beat_s;
    const double section_energy = start < 8 ? 0.85 : (start >= music_beats - 16 ? 1.1 : 1.0);
    slot.context.amplitude =
        std::clamp(dancer.amplitude * section_energy * rng.uniform(0.9, 1.1), 0.6, 1.4);
    slot.context.variant = rng.uniform_int(0, 5);
    slot.mirrored = repeat ? !previous.mirrored : rng.chance(dancer.mirror_bias);
    if (def.travels) {  // side steps go left unmirrored: head back towards the middle
      const double across = pos.dot(left);
      if (std::abs(across) > 0.3) slot.mirrored = across > 0;
    }
    const double ahead = pos.dot(forward);
    if (def.name == "march") {
      slot.context.travel = ahead > 0.4 ? -1 : (ahead < -0.4 ? 1 : rng.uniform_int(-1, 1));
    } else if (def.name == "jump") {
      slot.context.travel = rng.chance(0.3) ? (ahead > 0 ? -1 : 1) : 0;
      if (facing_away) slot.context.variant = 3;  // the half turn brings the dancer round
    }
    // The first move also covers the frames before the first beat.
    run_slot(slot, frame_of(start + def.beats));
    history.push_back(chosen);
    start += def.beats;
  }
  Slot end;
  end.move = &finish_move();
  end.start_beat = music_beats;
  end.context = dancer.carriage;
  end.context.beat_s = beat_s;
  if (frame < total_frames) run_slot(end, total_frames);

  dance.poses = grounder.poses();
  dance.roots = grounder.roots();
  smooth_and_clear_arms(dance, skeleton, request.fps);
  dance.planted = grounder.planted();
  dance.airborne = grounder.airborne();
  dance.max_plant_yaw_error = grounder.max_plant_yaw_error();
  return dance;
}

}  // namespace dancerl::corpus
