#pragma once
// The BVH format, parsed by us: HIERARCHY (ROOT / JOINT / End Site, OFFSET, CHANNELS with
// any order and any subset of the six channels), then MOTION (Frames, Frame Time, one line
// of values per frame). Strict: every problem is one line "path:LINE: what".

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "storage/interchange/axes.hpp"

namespace dancerl::interchange {

enum class ChannelKind { kPosition, kRotation };
struct Channel {
  ChannelKind kind = ChannelKind::kRotation;
  Axis axis = Axis::kX;
};
std::string channel_name(const Channel& channel);  // "Xposition", "Zrotation", ...

struct BvhJoint {
  std::string name;
  int parent = -1;             // index into BvhClip::joints, -1 for the root
  std::vector<int> children;   // joints (End Sites are not joints)
  Vec3 offset = Vec3::Zero();  // from the parent, file units
  std::vector<Channel> channels;
  int first_channel = 0;         // column of channels[0] in a frame line
  std::optional<Vec3> end_site;  // offset of an End Site child, if any
  int line = 0;                  // line of its ROOT / JOINT keyword (1-based)
};

struct BvhClip {
  std::vector<BvhJoint> joints;  // parents before children (file order)
  int channel_count = 0;         // values per frame line
  double frame_time_s = 0;
  int root_line = 0;           // line of ROOT
  int first_frame_line = 0;    // line of the first frame's values
  motion::RowMatrixXd values;  // (frames x channel_count), as written (degrees, units)
  int frames() const { return static_cast<int>(values.rows()); }
};

// `path` only names the file in errors.
Result<BvhClip> parse_bvh(std::string_view text, const std::string& path);
Result<BvhClip> read_bvh(const std::string& path);

}  // namespace dancerl::interchange
