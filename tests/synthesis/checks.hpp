#pragma once
// Physical checks the corpus tests share, computed on the motion as written (FK of
// core/motion), not on the generator's own bookkeeping.

#include <cstdint>
#include <string>
#include <vector>

#include "core/motion/fk.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/skeleton.hpp"

namespace dancerl::corpus::testing {

// A foot supports when its lowest sole point is within this of the floor in two
// consecutive frames; its ankle and ball must then move less than kMaxSupportSlide.
inline constexpr double kSupportHeight = 0.005;
inline constexpr double kMaxSupportSlide = 0.01;  // m per frame

struct FootStats {
  double min_sole_z = 1e9;           // over all frames and both feet, m
  double max_support_slide = 0;      // m per frame
  int support_pairs = 0;             // (frame, foot) pairs that supported
  int slides = 0;                    // of those, how many moved more than the limit
  std::vector<double> lowest_sole;   // (frames) the lower foot's lowest sole point
  std::vector<double> highest_sole;  // (frames) the higher foot's lowest sole point
};

// Over frames [begin, end) (end < 0: all).
FootStats foot_stats(const motion::Motion& motion, const motion::Skeleton& skeleton, int begin = 0,
                     int end = -1);

// The deepest overlap of body parts (clearance.hpp's deepest_intrusion) over frames
// [begin, end) of a motion, m (<= 0 when everything clears), and where it was.
double max_intrusion(const motion::Motion& motion, const motion::Skeleton& skeleton, int begin,
                     int end, std::string* where = nullptr);

// Distance of a point from the torso's axis, the segment Spine1 -> Spine3 (m).
double distance_to_torso_axis(const motion::Kinematics& k, int frame, const Eigen::Vector3d& p);

// A fresh, empty folder for a test under the build tree, removed again when the object
// goes (kept when DANCERL_KEEP_TEST_DIRS is set, to look at).
class TempDir {
 public:
  explicit TempDir(const std::string& name);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  operator const std::string&() const { return path_; }

 private:
  std::string path_;
};

// FNV-1a 64 of a file's bytes (0 when unreadable), to compare corpora byte for byte.
uint64_t file_hash(const std::string& path);

}  // namespace dancerl::corpus::testing
