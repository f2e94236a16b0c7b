// assimp (Debian's assimp-utils) as an independent parser of both exports: `assimp info`
// for the scene's structure and `assimp dump` for the animation's duration, tick rate and
// keys. Skipped when assimp is not installed (deploy/install-deps.sh installs it).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "core/common/binary_io.hpp"
#include "core/motion/rotation.hpp"
#include "storage/interchange/axes.hpp"
#include "storage/interchange/bvh_export.hpp"
#include "storage/interchange/gltf_export.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

bool have_assimp() {
  return testing::run("command -v assimp").exit_code == 0;
}

// "Nodes:              29" -> 29 (-1 when absent).
int info_count(const std::string& info, const std::string& label) {
  const std::regex re(label + ":\\s+([0-9]+)");
  std::smatch m;
  return std::regex_search(info, m, re) ? std::stoi(m[1]) : -1;
}

struct Dump {
  double duration_ticks = -1, ticks_per_second = -1;
  int node_anims = -1;
  std::string text;
};

Dump assimp_dump(const std::string& model, const std::string& xml) {
  Dump d;
  const testing::Run r = testing::run("assimp dump " + model + " " + xml);
  if (r.exit_code != 0) return d;
  std::ifstream in(xml);
  std::stringstream ss;
  ss << in.rdbuf();
  d.text = ss.str();
  std::smatch m;
  if (std::regex_search(
          d.text, m,
          std::regex("<Animation name=\"[^\"]*\" duration=\"([^\"]+)\" tick_cnt=\"([^\"]+)\""))) {
    d.duration_ticks = std::stod(m[1]);
    d.ticks_per_second = std::stod(m[2]);
  }
  if (std::regex_search(d.text, m, std::regex("<NodeAnimList num=\"([0-9]+)\"")))
    d.node_anims = std::stoi(m[1]);
  return d;
}

// The `key`-th position key of `node` in the dump: "x y z".
std::optional<Vec3> position_key(const Dump& d, const std::string& node, int key) {
  const size_t at = d.text.find("<NodeAnim node=\"" + node + "\">");
  if (at == std::string::npos) return std::nullopt;
  size_t pos = at;
  for (int k = 0; k <= key; ++k) {
    pos = d.text.find("<PositionKey time=", pos + 1);
    if (pos == std::string::npos) return std::nullopt;
  }
  std::istringstream values(d.text.substr(d.text.find('>', pos) + 1, 200));
  Vec3 v;
  values >> v.x() >> v.y() >> v.z();
  return v;
}

// The `key`-th rotation key of `node`: assimp prints x y z w.
std::optional<Eigen::Vector4d> rotation_key(const Dump& d, const std::string& node, int key) {
  const size_t at = d.text.find("<NodeAnim node=\"" + node + "\">");
  if (at == std::string::npos) return std::nullopt;
  size_t pos = at;
  for (int k = 0; k <= key; ++k) {
    pos = d.text.find("<RotationKey time=", pos + 1);
    if (pos == std::string::npos) return std::nullopt;
  }
  std::istringstream values(d.text.substr(d.text.find('>', pos) + 1, 200));
  Eigen::Vector4d q;
  values >> q[0] >> q[1] >> q[2] >> q[3];
  return q;
}

// assimp's local rotation keys at frame 300 against ours in y-up form, C R C^T, for every
// joint: this checks the axis and rotation conventions independently of our importer.
void expect_rotations_match(const Dump& d, const motion::Motion& m, int frame) {
  double worst = 0;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const auto key = rotation_key(d, std::string(motion::kJointNames[j]), frame);
    ASSERT_TRUE(key) << motion::kJointNames[j];
    const Eigen::Quaterniond q(
        rotation_to_y_up(motion::axis_angle_to_matrix(m.rotation(frame, j))));
    const double dot = std::abs(key->dot(Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())));
    worst = std::max(worst, 1.0 - dot);
  }
  std::printf("assimp rotation keys vs C R C^T at frame %d: max 1 - |q.q'| = %.2g\n", frame, worst);
  EXPECT_LT(worst, 1e-5);  // the dump prints 6 decimals
}

TEST(Assimp, ReadsTheBvh) {
  if (!have_assimp()) GTEST_SKIP() << "assimp (assimp-utils) is not installed";
  const std::string dir = testing::temp_dir("assimp_bvh");
  const motion::Motion m = testing::varied_motion(600, 30.0, 4);  // 20 s
  const std::string path = dir + "/dance.bvh";
  ASSERT_TRUE(write_bvh(path, m, motion::make_skeleton()));
  const testing::Run info = testing::run("assimp info " + path);
  ASSERT_EQ(info.exit_code, 0) << info.output;
  const int nodes = info_count(info.output, "Nodes");
  std::printf("assimp info dance.bvh: Nodes %d, Animations %d, Animation Channels %d, Bones %d\n",
              nodes, info_count(info.output, "Animations"),
              info_count(info.output, "Animation Channels"), info_count(info.output, "Bones"));
  EXPECT_EQ(nodes, 24 + 5);  // the joints and an "EndSite_" node per End Site
  EXPECT_EQ(info_count(info.output, "Animations"), 1);
  EXPECT_EQ(info_count(info.output, "Animation Channels"), 24);
  for (const auto& name : motion::kJointNames)
    EXPECT_NE(info.output.find(std::string(name)), std::string::npos) << name;
  const Dump d = assimp_dump(path, dir + "/dance.assxml");
  std::printf(
      "assimp dump dance.bvh: duration %.6g ticks at %.6g ticks/s = %.6f s, %d node animations\n",
      d.duration_ticks, d.ticks_per_second, d.duration_ticks / d.ticks_per_second, d.node_anims);
  EXPECT_NEAR(d.ticks_per_second, 30.0, 1e-6);
  EXPECT_NEAR(d.duration_ticks, 599.0, 1e-6);  // keys 0..599: 600 frames
  EXPECT_EQ(d.node_anims, 24);
  const auto key = position_key(d, "Pelvis", 300);
  ASSERT_TRUE(key);
  EXPECT_LT((*key - to_y_up(m.root_position.row(300).transpose())).norm(), 1e-5);
  expect_rotations_match(d, m, 300);
}

TEST(Assimp, ReadsTheGlb) {
  if (!have_assimp()) GTEST_SKIP() << "assimp (assimp-utils) is not installed";
  const std::string dir = testing::temp_dir("assimp_glb");
  const motion::Motion m = testing::varied_motion(600, 30.0, 4);
  const std::string path = dir + "/dance.glb";
  ASSERT_TRUE(write_glb(path, m, motion::make_skeleton()));
  const testing::Run info = testing::run("assimp info " + path);
  ASSERT_EQ(info.exit_code, 0) << info.output;
  const int nodes = info_count(info.output, "Nodes");
  std::printf(
      "assimp info dance.glb: Nodes %d, Meshes %d, Animations %d, Animation Channels %d, Bones %d, "
      "Vertices %d\n",
      nodes, info_count(info.output, "Meshes"), info_count(info.output, "Animations"),
      info_count(info.output, "Animation Channels"), info_count(info.output, "Bones"),
      info_count(info.output, "Vertices"));
  EXPECT_EQ(info_count(info.output, "Animations"), 1);
  EXPECT_EQ(info_count(info.output, "Meshes"), 1);
  EXPECT_EQ(info_count(info.output, "Bones"), 24);
  EXPECT_EQ(info_count(info.output, "Animation Channels"), 24);
  for (const auto& name : motion::kJointNames)
    EXPECT_NE(info.output.find(std::string(name)), std::string::npos) << name;
  const Dump d = assimp_dump(path, dir + "/dance.assxml");
  const double duration_s = d.duration_ticks / d.ticks_per_second;
  std::printf(
      "assimp dump dance.glb: duration %.6g ticks at %.6g ticks/s = %.6f s, %d node animations\n",
      d.duration_ticks, d.ticks_per_second, duration_s, d.node_anims);
  EXPECT_NEAR(duration_s, 599.0 / 30.0, 1e-4);
  EXPECT_EQ(d.node_anims, 24);
  const auto key = position_key(d, "Pelvis", 300);
  ASSERT_TRUE(key);
  EXPECT_LT((*key - to_y_up(m.root_position.row(300).transpose())).norm(), 1e-5);
  expect_rotations_match(d, m, 300);
}

}  // namespace
}  // namespace dancerl::interchange
