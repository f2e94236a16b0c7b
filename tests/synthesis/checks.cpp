#include "tests/synthesis/checks.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "synthesis/clearance.hpp"
#include "synthesis/ik.hpp"

namespace dancerl::corpus::testing {

FootStats foot_stats(const motion::Motion& motion, const motion::Skeleton& skeleton, int begin,
                     int end) {
  const motion::Kinematics k = motion::forward_kinematics(motion, skeleton);
  const SoleGeometry sole = sole_geometry(skeleton);
  if (end < 0) end = motion.frames();
  FootStats s;
  const auto sole_z = [&](int f, Side side) {
    const LegJoints j = leg_joints(side);
    return lowest_sole_z(sole, k.position(f, j.ankle), k.global_rotation(f, j.ankle),
                         k.position(f, j.foot), k.global_rotation(f, j.foot));
  };
  for (int f = begin; f < end; ++f) {
    const double l = sole_z(f, kLeft), r = sole_z(f, kRight);
    s.min_sole_z = std::min({s.min_sole_z, l, r});
    s.lowest_sole.push_back(std::min(l, r));
    s.highest_sole.push_back(std::max(l, r));
    if (f + 1 >= end) continue;
    for (const Side side : {kLeft, kRight}) {
      if (sole_z(f, side) >= kSupportHeight || sole_z(f + 1, side) >= kSupportHeight) continue;
      ++s.support_pairs;
      const LegJoints j = leg_joints(side);
      for (const int joint : {j.ankle, j.foot}) {
        Eigen::Vector3d d = k.position(f + 1, joint) - k.position(f, joint);
        d.z() = 0;
        s.max_support_slide = std::max(s.max_support_slide, d.norm());
        if (d.norm() > kMaxSupportSlide) ++s.slides;
      }
    }
  }
  return s;
}

double max_intrusion(const motion::Motion& motion, const motion::Skeleton& skeleton, int begin,
                     int end, std::string* where) {
  double worst = -1e9;
  for (int f = begin; f < end; ++f) {
    Pose pose;
    for (int j = 0; j < motion::kNumJoints; ++j)
      pose.local[static_cast<size_t>(j)] = motion::axis_angle_to_quat(motion.rotation(f, j));
    const Intrusion i = deepest_intrusion(
        pose_fk(pose, motion.root_position.row(f).transpose(), skeleton), skeleton);
    if (i.depth > worst) {
      worst = i.depth;
      if (where) *where = i.what + " at frame " + std::to_string(f);
    }
  }
  return worst;
}

double distance_to_torso_axis(const motion::Kinematics& k, int frame, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = k.position(frame, motion::kSpine1);
  const Eigen::Vector3d b = k.position(frame, motion::kSpine3);
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + t * (b - a))).norm();
}

TempDir::TempDir(const std::string& name) {
  // One folder per process, so tests running in parallel never share one.
  const auto dir = std::filesystem::path(DANCERL_BINARY_DIR) / "test_tmp" /
                   ("storage_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  path_ = dir.string();
}

TempDir::~TempDir() {
  std::error_code ignored;
  if (std::getenv("DANCERL_KEEP_TEST_DIRS") == nullptr) std::filesystem::remove_all(path_, ignored);
}

uint64_t file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return 0;
  uint64_t h = 1469598103934665603ull;
  for (auto it = std::istreambuf_iterator<char>(in); it != std::istreambuf_iterator<char>(); ++it)
    h = (h ^ static_cast<unsigned char>(*it)) * 1099511628211ull;
  return h;
}

}  // namespace dancerl::corpus::testing
