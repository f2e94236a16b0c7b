#include "storage/interchange/bvh_export.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>
#include <vector>

#include "core/common/binary_io.hpp"
#include "storage/interchange/axes.hpp"

namespace dancerl::interchange {
namespace {

using motion::kNumJoints;
using motion::kParents;

constexpr EulerOrder kOrder = {Axis::kZ, Axis::kX, Axis::kY};

void append(std::string& out, const char* format, auto... args) {
  char buffer[256];
  const int n = std::snprintf(buffer, sizeof buffer, format, args...);
  out.append(buffer, static_cast<size_t>(std::max(n, 0)));
}

void append_vec(std::string& out, const Vec3& v) {
  // %.6f: 1 um in metres; 0 prints as 0.000000 (never -0.000000).
  for (int c = 0; c < 3; ++c) append(out, " %.6f", v[c] == 0.0 ? 0.0 : v[c]);
}

std::vector<int> children_of(int joint) {
  std::vector<int> out;
  for (int j = 0; j < kNumJoints; ++j)
    if (kParents[j] == joint) out.push_back(j);
  return out;
}

void write_joint(std::string& out, const motion::Skeleton& skeleton, int joint, int depth,
                 double scale) {
  const std::string indent(static_cast<size_t>(depth), '\t');
  append(out, "%s%s %s\n%s{\n", indent.c_str(), joint == 0 ? "ROOT" : "JOINT",
         std::string(motion::kJointNames[joint]).c_str(), indent.c_str());
  const Vec3 offset =
      joint == 0 ? Vec3::Zero() : Vec3(to_y_up(skeleton.offsets.row(joint).transpose()) * scale);
  out += indent + "\tOFFSET";
  append_vec(out, offset);
  out += "\n";
  out += indent + (joint == 0 ? "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                                "Yrotation\n"
                              : "\tCHANNELS 3 Zrotation Xrotation Yrotation\n");
  const std::vector<int> children = children_of(joint);
  for (const int c : children) write_joint(out, skeleton, c, depth + 1, scale);
  if (children.empty()) {
    out += indent + "\tEnd Site\n" + indent + "\t{\n" + indent + "\t\tOFFSET";
    append_vec(out, to_y_up(leaf_end_offset(skeleton, joint)) * scale);
    out += "\n" + indent + "\t}\n";
  }
  out += indent + "}\n";
}

// Joint order of the channels in a frame line: depth-first as written above.
void channel_order(int joint, std::vector<int>& order) {
  order.push_back(joint);
  for (const int c : children_of(joint)) channel_order(c, order);
}

}  // namespace

Vec3 leaf_end_offset(const motion::Skeleton& skeleton, int joint) {
  const double h = skeleton.height_m;
  switch (joint) {
    // Toe tips: the foot joint is at the ball (73% of foot length from the heel), the toes
    // end 27% further, on the sole.
    case motion::kLeftFoot:
    case motion::kRightFoot:
      return {0, -0.27 * skeleton.foot_length_m,
              -(skeleton.ankle_height_m + skeleton.offsets(motion::kLeftFoot, 2))};
    case motion::kHead:
      return {0, 0, 0.130 * h};  // chin to vertex (skeleton.cpp's table)
    case motion::kLeftHand:
      return {0.054 * h, 0, 0};  // knuckles to fingertips: half the hand
    case motion::kRightHand:
      return {-0.054 * h, 0, 0};
    default:
      return Vec3::Zero();
  }
}

std::string bvh_text(const motion::Motion& motion, const motion::Skeleton& skeleton,
                     const BvhExportOptions& options) {
  const double scale = options.units == BvhUnits::kCentimetres ? 100.0 : 1.0;
  std::string out = "HIERARCHY\n";
  write_joint(out, skeleton, 0, 0, scale);
  std::vector<int> order;
  channel_order(0, order);
  const int n = motion.frames();
  append(out, "MOTION\nFrames: %d\nFrame Time: %.10f\n", n, 1.0 / motion.fps);
  out.reserve(out.size() + static_cast<size_t>(n) * (3 + 3 * kNumJoints) * 12);
  std::vector<Vec3> previous(kNumJoints, Vec3::Zero());
  const double degrees = 180.0 / std::numbers::pi;
  for (int f = 0; f < n; ++f) {
    const Vec3 root = to_y_up(motion.root_position.row(f).transpose()) * scale;
    std::string line;
    for (int c = 0; c < 3; ++c) append(line, c == 0 ? "%.6f" : " %.6f", root[c]);
    for (const int j : order) {
      const Mat3 r = rotation_to_y_up(motion::axis_angle_to_matrix(motion.rotation(f, j)));
      const Vec3 e =
          f == 0 ? matrix_to_euler(kOrder, r) : matrix_to_euler_near(kOrder, r, previous[j]);
      previous[j] = e;
      for (int c = 0; c < 3; ++c) {
        const double d = e[c] * degrees;
        append(line, " %.6f", std::abs(d) < 5e-7 ? 0.0 : d);
      }
    }
    out += line;
    out += '\n';
  }
  return out;
}

Status write_bvh(const std::string& path, const motion::Motion& motion,
                 const motion::Skeleton& skeleton, const BvhExportOptions& options) {
  const std::string text = bvh_text(motion, skeleton, options);
  return write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

}  // namespace dancerl::interchange
