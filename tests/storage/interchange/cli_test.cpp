// The commands, run as the dancerl executable: export with music and video, import,
// `corpus add`, and the one-line errors with a non-zero exit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/common/binary_io.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "storage/interchange/bvh_export.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

namespace fs = std::filesystem;
using testing::dancerl_exe;
using testing::run;

std::string write_tone(const std::string& path, double seconds) {
  std::vector<float> s(static_cast<size_t>(seconds * 22050));
  for (size_t i = 0; i < s.size(); ++i)
    s[i] = (i % 11025 < 600) ? 0.5f * static_cast<float>((i % 20) < 10 ? 1 : -1) : 0.0f;
  EXPECT_TRUE(music::write_wav(path, s, 22050));
  return path;
}

int line_count(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(InterchangeCli, ExportBvhWithMusicThenImport) {
  const std::string dir = testing::temp_dir("cli_bvh");
  const motion::Motion m = testing::varied_motion(90);
  ASSERT_TRUE(motion::write_motion(dir + "/dance.motion", m));
  const std::string music = write_tone(dir + "/song.wav", 3.0);
  const auto ex = run(dancerl_exe() + " export " + dir + "/dance.motion --out " + dir +
                      "/out/dance.bvh --music " + music);
  // The output folder does not exist: a clear error, nothing written.
  EXPECT_NE(ex.exit_code, 0);
  EXPECT_EQ(line_count(ex.output), 1) << ex.output;
  EXPECT_NE(ex.output.find(dir + "/out/dance.bvh"), std::string::npos) << ex.output;

  const auto ok = run(dancerl_exe() + " export " + dir + "/dance.motion --out " + dir +
                      "/dance.bvh --music " + music);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("90 frames at 30 fps (3.000 s)"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("music: copied to " + dir + "/dance.wav"), std::string::npos)
      << ok.output;
  EXPECT_EQ(*read_file_bytes(dir + "/dance.wav"), *read_file_bytes(music));

  const auto im =
      run(dancerl_exe() + " import " + dir + "/dance.bvh --out " + dir + "/back.motion");
  ASSERT_EQ(im.exit_code, 0) << im.output;
  EXPECT_NE(im.output.find("24 joints (SMPL names), 90 frames at 30 fps, unit m"),
            std::string::npos)
      << im.output;
  const auto back = motion::read_motion(dir + "/back.motion");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->frames(), 90);
  EXPECT_EQ(back->fps, 30.0);
  EXPECT_LT(testing::max_joint_error_m(m, *back), 1e-3);
}

TEST(InterchangeCli, ExportGlbWithMusicAndVideo) {
  const std::string dir = testing::temp_dir("cli_glb");
  ASSERT_TRUE(motion::write_motion(dir + "/dance.motion", testing::varied_motion(30)));
  const std::string music = write_tone(dir + "/song.wav", 1.0);
  const auto r = run(dancerl_exe() + " export " + dir + "/dance.motion --out " + dir +
                     "/dance.glb --music " + music + " --with-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::file_size(dir + "/dance.glb") > 1000);
  EXPECT_TRUE(fs::exists(dir + "/dance.wav"));
  ASSERT_TRUE(fs::exists(dir + "/dance.mp4")) << r.output;
  EXPECT_GT(fs::file_size(dir + "/dance.mp4"), 1000u);
  EXPECT_NE(r.output.find("video: " + dir + "/dance.mp4 (rendered with the dancerl_render library"),
            std::string::npos)
      << r.output;
}

TEST(InterchangeCli, OneLineErrors) {
  const std::string dir = testing::temp_dir("cli_errors");
  ASSERT_TRUE(motion::write_motion(dir + "/dance.motion", testing::varied_motion(5)));
  const auto fbx =
      run(dancerl_exe() + " export " + dir + "/dance.motion --out " + dir + "/dance.fbx");
  EXPECT_EQ(fbx.exit_code, 1);
  EXPECT_EQ(fbx.output, "dancerl: error: " + dir +
                            "/dance.fbx: unknown export format '.fbx' (use .bvh or .glb)\n");
  const auto missing =
      run(dancerl_exe() + " export " + dir + "/none.motion --out " + dir + "/x.bvh");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(line_count(missing.output), 1);
  EXPECT_NE(missing.output.find(dir + "/none.motion"), std::string::npos);
  const auto not_wav = run(dancerl_exe() + " export " + dir + "/dance.motion --out " + dir +
                           "/x.bvh --music " + dir + "/dance.motion");
  EXPECT_EQ(not_wav.exit_code, 1);
  EXPECT_EQ(not_wav.output,
            "dancerl: error: " + dir +
                "/dance.motion: not a readable audio file (WAV, FLAC, OGG, MP3 are read; "
                "libsndfile: Format not recognised.)\n");
  EXPECT_FALSE(fs::exists(dir + "/x.bvh"));

  std::string text = bvh_text(testing::varied_motion(4), motion::make_skeleton());
  text.replace(text.rfind(' '), 1, " 1e5x ");  // last frame: a non-number, one value more
  std::ofstream(dir + "/bad.bvh") << text;
  const auto bad = run(dancerl_exe() + " import " + dir + "/bad.bvh --out " + dir + "/bad.motion");
  EXPECT_EQ(bad.exit_code, 1);
  const int last_line = line_count(text);
  EXPECT_EQ(bad.output, "dancerl: error: " + dir + "/bad.bvh:" + std::to_string(last_line) +
                            ": frame 3: value 75 '1e5x' is not a finite number\n");
  EXPECT_FALSE(fs::exists(dir + "/bad.motion"));
  const auto glb = run(dancerl_exe() + " import " + dir + "/dance.glb --out " + dir + "/x.motion");
  EXPECT_EQ(glb.exit_code, 1);
  EXPECT_EQ(glb.output,
            "dancerl: error: " + dir + "/dance.glb: import reads BVH files (.bvh) only\n");
}

TEST(InterchangeCli, CorpusAddFromBvh) {
  const auto help = run(dancerl_exe() + " corpus add --help");
  if (help.exit_code != 0) GTEST_SKIP() << "no `corpus` command group to add to: " << help.output;
  const std::string dir = testing::temp_dir("cli_corpus");
  std::ofstream(dir + "/take.bvh")
      << bvh_text(testing::varied_motion(200), motion::make_skeleton());
  std::vector<float> clicks(22050 * 7);
  for (size_t i = 0; i < clicks.size(); ++i)
    clicks[i] = (i % 11025) < 300 ? 0.7f * ((i % 22) < 11 ? 1.f : -1.f) : 0.f;
  ASSERT_TRUE(music::write_wav(dir + "/take.wav", clicks, 22050));
  const auto r = run(dancerl_exe() + " corpus add " + dir + "/corpus " + dir +
                     "/take.bvh --music " + dir + "/take.wav");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("new corpus, clip 'take' (200 frames, motions/take.motion)"),
            std::string::npos)
      << r.output;
  const auto info = run(dancerl_exe() + " corpus info " + dir + "/corpus");
  EXPECT_EQ(info.exit_code, 0) << info.output;
}

}  // namespace
}  // namespace dancerl::interchange
