#include "tests/storage/interchange/test_motion.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/motion/fk.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::interchange::testing {

motion::Motion varied_motion(int frames, double fps, int seed) {
  const motion::Skeleton skeleton = motion::make_skeleton();
  motion::Motion m = motion::rest_motion(frames, skeleton, fps);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    m.root_position.row(f) << 0.8 * std::sin(0.7 * t + seed), 0.5 * std::cos(0.4 * t) - 0.5,
        skeleton.offsets(0, 2) - 0.05 + 0.08 * std::sin(3.1 * t);
    for (int j = 0; j < motion::kNumJoints; ++j) {
      const double k = j + 1 + 0.37 * seed;
      Eigen::Vector3d a(0.6 * std::sin(1.3 * t + 0.5 * k),
                        0.5 * std::sin(0.9 * t * (1 + 0.05 * k) + k),
                        0.7 * std::cos(1.1 * t + 0.3 * k));
      if (j == motion::kPelvis) a.z() = 2.8 * std::sin(0.35 * t);  // turns beyond +-160 deg
      if (j == motion::kLeftKnee || j == motion::kRightKnee)
        a = Eigen::Vector3d(1.2 + 1.1 * std::sin(2.0 * t + k), 0.1, 0.05);  // flexes past 90 deg
      if (j == motion::kLeftShoulder) a = Eigen::Vector3d(0.3, 0.2, 2.4 * std::sin(0.8 * t));
      m.set_rotation(f, j, a);
    }
  }
  return m;
}

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::path(DANCERL_BINARY_DIR) / "test_tmp" / "interchange" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

double max_joint_error_m(const motion::Motion& a, const motion::Motion& b) {
  const motion::Skeleton skeleton = motion::make_skeleton();
  const motion::RowMatrixXd pa = motion::joint_positions(a, skeleton);
  const motion::RowMatrixXd pb = motion::joint_positions(b, skeleton);
  if (pa.rows() != pb.rows()) return INFINITY;
  double worst = 0;
  for (int f = 0; f < pa.rows(); ++f)
    for (int j = 0; j < motion::kNumJoints; ++j)
      worst = std::max(worst, (pa.block<1, 3>(f, 3 * j) - pb.block<1, 3>(f, 3 * j)).norm());
  return worst;
}

Run run(const std::string& command) {
  return dancerl::testing::run_shell(command + " 2>&1");
}

}  // namespace dancerl::interchange::testing
