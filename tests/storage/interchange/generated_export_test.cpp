// A 20 s generated dance (`dancerl generate` with a freshly trained
// tiny model) exports to a BVH of exactly 600 frames at 30 fps, and to a glb.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <cstdio>
#include <string>

#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;

TEST(GeneratedExport, TwentySecondsBecomeSixHundredBvhFrames) {
  const fs::path dir = fs::temp_directory_path() / ("dancerl_gen_export_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string corpus = (dir / "corpus").string(), ckpt = (dir / "tiny.ckpt").string();
  ASSERT_EQ(run_dancerl("corpus make --out " + corpus + " --tracks 5 --dancers 1").exit_code, 0);
  const auto trained = run_dancerl("pretrain --corpus " + corpus + " --out " + ckpt +
                                   " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  // Every corpus track is 20-40 s long.
  const std::string motion = (dir / "dance.motion").string(), bvh = (dir / "dance.bvh").string();
  const auto generated = run_dancerl("generate --ckpt " + ckpt + " --music " + corpus + "/music/t00.wav --seconds 20 --out " +
                                     motion + " --steps 4 --threads 1");
  ASSERT_EQ(generated.exit_code, 0) << generated.output;
  EXPECT_NE(generated.output.find("(600 frames)"), std::string::npos) << generated.output;
  const auto exported = run_dancerl("export " + motion + " --out " + bvh);
  ASSERT_EQ(exported.exit_code, 0) << exported.output;

  std::ifstream in(bvh);
  std::string line, frames, frame_time;
  while (std::getline(in, line)) {
    if (line.rfind("Frames:", 0) == 0) frames = line;
    if (line.rfind("Frame Time:", 0) == 0) frame_time = line;
  }
  EXPECT_EQ(frames, "Frames: 600");
  ASSERT_FALSE(frame_time.empty());
  EXPECT_NEAR(std::stod(frame_time.substr(11)), 1.0 / 30.0, 1e-6) << frame_time;

  const auto glb = run_dancerl("export " + motion + " --out " + (dir / "dance.glb").string());
  EXPECT_EQ(glb.exit_code, 0) << glb.output;

  // On a real corpus clip: export -> import keeps every joint within 1 mm,
  // the frame count and the frame rate.
  std::string clip;  // the first clip of the corpus (its dancers are drawn from a pool)
  for (const auto& entry : fs::directory_iterator(corpus + "/motions"))
    if (clip.empty() || entry.path().string() < clip) clip = entry.path().string();
  const std::string clip_bvh = (dir / "clip.bvh").string(),
                    back = (dir / "back.motion").string();
  ASSERT_EQ(run_dancerl("export " + clip + " --out " + clip_bvh).exit_code, 0);
  const auto imported = run_dancerl("import " + clip_bvh + " --out " + back);
  ASSERT_EQ(imported.exit_code, 0) << imported.output;
  const auto a = motion::read_motion(clip), b = motion::read_motion(back);
  ASSERT_TRUE(a.has_value() && b.has_value());
  ASSERT_EQ(a->frames(), b->frames());
  EXPECT_EQ(a->fps, b->fps);
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const double error = (motion::joint_positions(*a, skeleton) - motion::joint_positions(*b, skeleton)).cwiseAbs().maxCoeff();
  std::printf("corpus clip %s: %d frames, BVH round trip max joint coordinate error %.4f mm\n", clip.c_str(), a->frames(),
              error * 1e3);
  EXPECT_LT(error, 1e-3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl
