// Runs the real `dancerl render` and checks its outputs, exit codes and one-line errors.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/motion/motion_file.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl::render {
namespace {

namespace fs = std::filesystem;

using dancerl::testing::read_text;
using dancerl::testing::SplitResult;

class RenderCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dancerl_render_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    const motion::Skeleton skeleton = motion::make_skeleton(1.70);
    motion::Motion clip = motion::rest_motion(30, skeleton);
    for (int f = 0; f < 30; ++f) clip.root_position(f, 0) = 0.02 * f;
    ASSERT_TRUE(motion::write_motion(path("clip.motion"), clip).has_value());
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // stdout and stderr apart: the errors are checked to be one line on stderr.
  SplitResult run(const std::string& args) {
    return dancerl::testing::run_dancerl_split("render " + args, dir_);
  }

  fs::path dir_;
};

TEST_F(RenderCommand, WritesAVideo) {
  const auto r = run(path("clip.motion") + " --out " + path("clip.mp4") +
                     " --width 320 --height 240 --seconds 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("15 frames"), std::string::npos) << r.out;
  cv::VideoCapture capture(path("clip.mp4"));
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), 320);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_COUNT), 15);
}

TEST_F(RenderCommand, WritesAStillFrame) {
  const auto r = run(path("clip.motion") + " --frame 12 --out " + path("frame.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(cv::imread(path("frame.png")).size(), cv::Size(640, 480));
}

// Every failure is one line on stderr naming the problem, a non-zero exit, and no output.
void expect_one_line_error(const SplitResult& r, const std::string& expected) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
}

TEST_F(RenderCommand, LabelsNeedAClipEach) {
  const auto ok = run(path("clip.motion") + " --beside " + path("clip.motion") +
                      " --labels base,fine-tuned --frame 3 --out " + path("frame.png"));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto extra = run(path("clip.motion") + " --labels base,fine-tuned --frame 3 --out " + path("one.png"));
  EXPECT_NE(extra.exit_code, 0);
  EXPECT_NE(extra.err.find("--labels gives 2 captions for 1 clip"), std::string::npos) << extra.err;
  EXPECT_FALSE(fs::exists(path("one.png")));
}

TEST_F(RenderCommand, MissingMotionFile) {
  expect_one_line_error(run(path("none.motion") + " --out " + path("a.mp4")), "none.motion");
  EXPECT_FALSE(fs::exists(path("a.mp4")));
}

TEST_F(RenderCommand, BadChecksum) {
  std::string bytes = read_text(path("clip.motion"));
  bytes[100] ^= 0x55;  // inside the payload
  std::ofstream(path("corrupt.motion"), std::ios::binary) << bytes;
  const auto r = run(path("corrupt.motion") + " --out " + path("a.mp4"));
  expect_one_line_error(r, "corrupt.motion");
  EXPECT_NE(r.err.find("checksum"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("a.mp4")));
}

TEST_F(RenderCommand, UnwritableOutput) {
  expect_one_line_error(run(path("clip.motion") + " --out " + path("no/such/dir/a.mp4")),
                        "no/such/dir/a.mp4");
}

TEST_F(RenderCommand, BadSize) {
  expect_one_line_error(run(path("clip.motion") + " --out " + path("a.mp4") + " --width 641"),
                        "641");
  EXPECT_FALSE(fs::exists(path("a.mp4")));
}

}  // namespace
}  // namespace dancerl::render
