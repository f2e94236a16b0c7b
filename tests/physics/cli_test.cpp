// `dancerl physics mjcf` and `dancerl physics imitate`, run as a user would.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/motion/motion_file.hpp"
#include "core/physics/humanoid.hpp"
#include "tests/physics/test_motions.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::physics {
namespace {

namespace fs = std::filesystem;

using dancerl::testing::CommandResult;
using dancerl::testing::run_dancerl;

fs::path temp_dir() {
  const fs::path dir =
      fs::temp_directory_path() / ("dancerl_physics_cli_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

TEST(PhysicsCli, MjcfWritesAModelMuJoCoLoads) {
  const fs::path out = temp_dir() / "humanoid.xml";
  const CommandResult r = run_dancerl("physics mjcf --out " + out.string() + " --height 1.8");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("24 bodies"), std::string::npos) << r.output;
  char error[1000] = "";
  mjModel* m = mj_loadXML(out.c_str(), nullptr, error, sizeof error);
  ASSERT_NE(m, nullptr) << error;
  EXPECT_EQ(m->nbody, 25);
  EXPECT_EQ(m->nu, 69);
  mj_deleteModel(m);
  fs::remove_all(out.parent_path());
}

TEST(PhysicsCli, MjcfRejectsABadHeight) {
  const CommandResult r = run_dancerl("physics mjcf --out /tmp/never.xml --height 7");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists("/tmp/never.xml"));
}

TEST(PhysicsCli, ImitatePrintsRewardsAsJson) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "stand.motion", out = dir / "imitated.motion";
  ASSERT_TRUE(
      motion::write_motion(in.string(), motion::rest_motion(60, motion::make_skeleton(1.70))));
  const CommandResult r =
      run_dancerl("physics imitate " + in.string() + " --json --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t at = r.output.find("\"r_imit\": ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_GT(std::stod(r.output.substr(at + 10)), 0.99) << r.output;
  EXPECT_NE(r.output.find("\"failed\": false"), std::string::npos) << r.output;
  const auto imitated = motion::read_motion(out.string());
  ASSERT_TRUE(imitated.has_value());
  EXPECT_EQ(imitated->frames(), 60);
  fs::remove_all(dir);
}

TEST(PhysicsCli, ImitateNamesAMissingFile) {
  const CommandResult r = run_dancerl("physics imitate /nonexistent/x.motion");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/nonexistent/x.motion"), std::string::npos) << r.output;
}

// `dancerl score`: both rewards and the metrics, as JSON and as a table; bad input named.
TEST(PhysicsCli, ScorePrintsRewardsAndMetrics) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "arm.motion", nan = dir / "short.motion";
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::Motion arm = testing::arm_through_torso(testing::squat_dance(skeleton, 90), 30, 30);
  ASSERT_TRUE(motion::write_motion(in.string(), arm));
  CommandResult r = run_dancerl("score " + in.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key :
       {"\"r_imit\":", "\"r_anti\":", "\"r_policy\":", "\"failed\":", "\"penetration_rate\":",
        "\"pfc\":", "\"magnitude\":", "\"mean_residual_force\":"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
  EXPECT_EQ(r.output.find("\"bas\":"), std::string::npos) << r.output;  // no music given
  const size_t at = r.output.find("\"penetration_rate\":");
  EXPECT_GT(std::stod(r.output.substr(at + 19)), 0.0) << r.output;
  r = run_dancerl("score " + in.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("r_imit"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("penetration_rate"), std::string::npos) << r.output;
  // (A NaN cannot reach a .motion file: write_motion refuses it; score_test covers NaN.)
  ASSERT_TRUE(motion::write_motion(nan.string(), motion::slice(arm, 0, 2)));
  r = run_dancerl("score " + nan.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("at least 3"), std::string::npos) << r.output;
  r = run_dancerl("score " + in.string() + " --beats-from-music /nonexistent/m.wav");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/m.wav"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// `dancerl render --imitated`: two bodies side by side, penetrating parts in red.
TEST(PhysicsCli, RenderImitatedPaintsPenetrationRed) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "arm.motion", png = dir / "still.png", plain = dir / "plain.png";
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  ASSERT_TRUE(motion::write_motion(
      in.string(), testing::arm_through_torso(testing::squat_dance(skeleton, 90), 30, 30)));
  CommandResult r =
      run_dancerl("render " + in.string() + " --imitated --frame 45 --out " + png.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("r_imit"), std::string::npos) << r.output;
  r = run_dancerl("render " + in.string() + " --no-highlight --frame 45 --out " + plain.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat highlighted = cv::imread(png.string()), normal = cv::imread(plain.string());
  ASSERT_FALSE(highlighted.empty());
  ASSERT_FALSE(normal.empty());
  auto red_pixels = [](const cv::Mat& image) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) {
        const cv::Vec3b p = image.at<cv::Vec3b>(y, x);  // BGR
        n += p[2] > 150 && p[1] < 90 && p[0] < 90;
      }
    return n;
  };
  EXPECT_GT(red_pixels(highlighted), 50);
  EXPECT_EQ(red_pixels(normal), 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl::physics
