#pragma once
// Grounding: turns what the choreography asks for (joint rotations, heading, a pelvis
// offset, which feet carry weight) into a motion whose feet obey the floor.
//
// - A foot that carries weight is pinned: where it touches down it stays (position and
//   yaw) until it lifts. The root follows the supporting feet (each planted foot says
//   where the pelvis must be given the pose's legs; the weights blend them), and leg IK
//   pins every planted foot exactly, flat on the floor.
// - A swinging foot flies from where it lifted to where it lands along the pose's own
//   path plus a correction that blends from the one end to the other, lifted clear of the
//   floor in between; no sole point ever goes below z = 0.
// - In the air (a jump) the root follows a ballistic parabola (g = 9.81 m/s^2) between
//   the take-off and the landing.
// Blocks (one move each) are grounded one after another, so the choreography can look at
// where the dancer is before it picks the next move.

#include <array>
#include <vector>

#include "core/motion/motion.hpp"
#include "synthesis/ik.hpp"
#include "synthesis/pose.hpp"

namespace dancerl::corpus {

struct FrameIntent {
  Pose pose;                          // local rotations; joint 0 relative to the heading
  double heading = 0;                 // yaw of the dancer's frame about +z (rad); 0 faces -y
  Vec3 pelvis_offset = Vec3::Zero();  // pelvis displacement in the heading frame, m
  std::array<bool, 2> planted = {true, true};  // left, right foot carry weight
  double weight_left = 0.5;                    // share of the weight on the left foot when both do
  bool airborne = false;                       // both feet off the floor in a jump
  Vec2 flight_velocity = Vec2::Zero();         // horizontal velocity in the air, heading frame, m/s
};

// The supporting feet glide at `velocity` (world, m/s), ramped in and out over 5 frames:
// the foot-skating artifact.
struct SkateWindow {
  int start_frame = 0;
  int end_frame = 0;  // exclusive
  Vec2 velocity = Vec2::Zero();
};

struct GroundingConfig {
  double fps = 30.0;
  Vec2 start_xy = Vec2::Zero();
  double swing_clearance_m = 0.05;  // least lift of a swinging foot mid-step
  double gravity = 9.81;
  std::vector<SkateWindow> skate;
};

class Grounder {
 public:
  Grounder(const motion::Skeleton& skeleton, GroundingConfig config);

  // Grounds the next frames. The last frame of a block is treated as planted on both feet.
  void add_block(std::vector<FrameIntent> block);

  int frames() const { return static_cast<int>(poses_.size()); }
  Vec2 position_xy() const;  // the root's floor position at the last frame
  const std::vector<Pose>& poses() const { return poses_; }
  const std::vector<Vec3>& roots() const { return roots_; }
  // Per frame: which feet carried weight, and whether the body was in the air.
  const std::vector<std::array<bool, 2>>& planted() const { return planted_; }
  const std::vector<bool>& airborne() const { return airborne_; }

  motion::Motion motion() const;
  // The largest yaw (rad) between a planted foot and the pelvis: what the hip has to turn
  // (it turns at most 0.9 rad; beyond, the ankle twists), for checks.
  double max_plant_yaw_error() const { return max_plant_yaw_error_; }

 private:
  struct Anchor {
    bool set = false;
    Vec3 world = Vec3::Zero();     // where the ankle is pinned
    Vec3 estimate = Vec3::Zero();  // world minus the pelvis offset at touch-down
    double yaw = 0;
    double heading = 0;  // the dancer's heading at touch-down
    int since_touch = 0;
  };
  struct FootEnd {  // a foot at the last grounded frame, for swings that start a block
    Vec3 ankle = Vec3::Zero();
    Vec3 raw_ankle = Vec3::Zero();
    double yaw = 0;
    double twist = 0;
  };

  struct Work;  // per-frame work of one block (grounding.cpp)
  struct BlockConstants {
    double dt = 0;         // s per frame
    double ankle_h = 0;    // the ankle's height above the floor when the foot is flat, m
    double leg_reach = 0;  // hip to ankle of a straight leg, less 4 mm, m
  };

  double skate_profile(int frame, Vec2* velocity) const;
  // The stages of add_block, in order: the share of the weight on the left foot per frame,
  // the roots (anchors set at touch-down), the pelvis lowered where planted legs need it,
  // the flights, the planted feet pinned, the swinging feet.
  std::vector<double> support_weights(const std::vector<FrameIntent>& block) const;
  void place_roots(const std::vector<FrameIntent>& block, const std::vector<double>& weight_left,
                   const BlockConstants& c, std::vector<Work>& work);
  void lower_pelvis(const std::vector<FrameIntent>& block, std::vector<Work>& work);
  void fly(const std::vector<FrameIntent>& block, double dt, std::vector<Work>& work) const;
  void pin_feet(const std::vector<FrameIntent>& block, std::vector<Work>& work);
  void swing_feet(const std::vector<FrameIntent>& block, const BlockConstants& c,
                  std::vector<Work>& work) const;

  motion::Skeleton skeleton_;
  GroundingConfig config_;
  SoleGeometry sole_;
  std::array<Anchor, 2> anchors_;
  std::array<FootEnd, 2> last_;
  std::vector<Pose> poses_;
  std::vector<Vec3> roots_;
  std::vector<std::array<bool, 2>> planted_;
  std::vector<bool> airborne_;
  double max_plant_yaw_error_ = 0;
  double last_drop_ = 0;  // pelvis lowering at the last frame, eased out into the next block
};

}  // namespace dancerl::corpus
