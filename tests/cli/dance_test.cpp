// `dancerl dance` end to end on a 6 s MP3 made from a corpus track, with the shipped base
// model: the MP4 has an audio stream (ffprobe), the .glb's animation lasts the song
// (`assimp dump`: duration / ticks per second, within one frame), the BVH parses
// (`dancerl import` reads it back, every frame), summary.json holds the song's tempo and
// finite metrics. Skipped when ffmpeg, ffprobe or assimp is missing.
//
// Looked at by eye (frame 90 of dance.mp4, 640x480, extracted with
// `ffmpeg -ss 3 -i dance.mp4 -frames:v 1`, kept as build/tests/cli/dance_frame.png):
// one dancer on the checker floor, facing the camera, whole body in the picture, both feet
// on the floor; the left arm (orange) bent with its hand on the waist, the right hand (blue)
// across the belly; no part red in this frame (a hand crossing into the thigh is drawn red
// in other frames of the dances seen while writing this test).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "core/motion/motion_file.hpp"
#include "tests/cli/song.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::cli {
namespace {

namespace fs = std::filesystem;
using dancerl::testing::dancerl_exe;

constexpr double kSongS = 6.0;
constexpr double kFrameS = 1.0 / 30;

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class DanceCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* tool : {"ffmpeg", "ffprobe", "assimp"})
      if (!testing::have(tool)) GTEST_SKIP() << tool << " is not installed";
    dir_ = (fs::temp_directory_path() / ("dancerl_dance_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
    song_ = testing::make_song(dir_, kSongS);
    ASSERT_FALSE(song_.mp3.empty()) << "ffmpeg could not encode the MP3";
  }
  void TearDown() override {
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  std::string dir_;
  testing::Song song_;
};

TEST_F(DanceCommand, Mp3ToVideoGlbBvhAndSummary) {
  const std::string out = dir_ + "/out";
  const auto r = testing::shell(dancerl_exe() + " dance " + song_.mp3 + " --model base --out " +
                                out + " --threads 2 --steps 20 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("dance "), std::string::npos) << r.text;  // the progress line
  EXPECT_NE(r.text.find("r_imit"), std::string::npos) << r.text;

  // The video has the music: ffprobe lists an audio stream beside the video.
  const auto streams = testing::shell(
      "ffprobe -v error -show_entries stream=codec_type -of csv=p=0 " + out + "/dance.mp4");
  ASSERT_EQ(streams.exit_code, 0) << streams.text;
  EXPECT_NE(streams.text.find("video"), std::string::npos) << streams.text;
  EXPECT_NE(streams.text.find("audio"), std::string::npos) << streams.text;

  // The glb: assimp reads one animation; its last key is at (frames - 1) / 30 s, so the
  // song's 180 frames last 179 / 30 s: one frame short of the song, not more.
  const auto info = testing::shell("assimp info " + out + "/dance.glb");
  ASSERT_EQ(info.exit_code, 0) << info.text;
  EXPECT_TRUE(std::regex_search(info.text, std::regex("Animations:\\s+1\n"))) << info.text;
  const auto dumped = testing::shell("assimp dump " + out + "/dance.glb " + dir_ + "/dance.xml");
  ASSERT_EQ(dumped.exit_code, 0) << dumped.text;
  std::smatch m;
  const std::string xml = read_all(dir_ + "/dance.xml");
  ASSERT_TRUE(std::regex_search(
      xml, m,
      std::regex("<Animation name=\"[^\"]*\" duration=\"([^\"]+)\" tick_cnt=\"([^\"]+)\"")));
  const double duration_s = std::stod(m[1]) / std::stod(m[2]);
  EXPECT_NEAR(duration_s, kSongS, kFrameS + 1e-3);
  EXPECT_LT(duration_s, kSongS);
  EXPECT_TRUE(fs::exists(out + "/dance.wav"));  // the music beside the glb, as WAV

  // The BVH parses back into the same number of frames.
  const auto imported = testing::shell(dancerl_exe() + " import " + out + "/dance.bvh --out " +
                                       dir_ + "/back.motion");
  ASSERT_EQ(imported.exit_code, 0) << imported.text;
  const auto back = motion::read_motion(dir_ + "/back.motion");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->frames(), static_cast<int>(std::lround(kSongS * 30)));

  // summary.json: the length, the song's tempo (the corpus track's BPM), finite metrics.
  const auto summary = nlohmann::json::parse(read_all(out + "/summary.json"));
  EXPECT_EQ(summary["frames"].get<int>(), 180);
  EXPECT_NEAR(summary["dance_s"].get<double>(), kSongS, 1e-9);
  EXPECT_GT(summary["tempo_bpm"].get<double>(), 60);
  EXPECT_LT(summary["tempo_bpm"].get<double>(), 200);
  for (const char* key : {"penetration_rate", "pfc", "r_imit", "bas"}) {
    EXPECT_TRUE(std::isfinite(summary[key].get<double>())) << key;
    EXPECT_GE(summary[key].get<double>(), 0) << key;
  }
  EXPECT_LE(summary["r_imit"].get<double>(), 1.0);
  EXPECT_EQ(summary["files"]["video"].get<std::string>(), out + "/dance.mp4");

  // One frame for the eye, kept in the build tree (tests/cli/dance_frame.png).
  const fs::path frame = fs::path(DANCERL_BINARY_DIR) / "tests" / "cli" / "dance_frame.png";
  fs::create_directories(frame.parent_path());
  const auto png = testing::shell("ffmpeg -y -loglevel error -ss 3 -i " + out +
                                  "/dance.mp4 -frames:v 1 " + frame.string());
  EXPECT_EQ(png.exit_code, 0) << png.text;
  EXPECT_GT(fs::file_size(frame), 10000u);
}

// --model RUN takes runs/RUN/learner.state (here the shipped model's file under that name:
// load_model tells the kinds apart by their magic), --seconds cuts the dance, OGG is read.
TEST_F(DanceCommand, RunModelAndSeconds) {
  fs::create_directories(dir_ + "/runs/myrun");
  fs::copy_file(std::string(DANCERL_SOURCE_DIR) + "/models/base-small.ckpt",
                dir_ + "/runs/myrun/learner.state");
  const std::string out = dir_ + "/short";
  const auto r =
      testing::shell("cd " + dir_ + " && " + dancerl_exe() + " dance " + song_.ogg +
                     " --model myrun --seconds 5 --out " + out + " --threads 2 --steps 5");
  ASSERT_EQ(r.exit_code, 0) << r.text;
  const auto summary = nlohmann::json::parse(read_all(out + "/summary.json"));
  EXPECT_EQ(summary["model"].get<std::string>(), "run myrun (runs/myrun/learner.state)");
  EXPECT_EQ(summary["frames"].get<int>(), 150);
  EXPECT_NEAR(summary["song_s"].get<double>(), kSongS, kFrameS);
}

TEST_F(DanceCommand, ModelThatIsNoRunIsOneLine) {
  fs::create_directories(dir_ + "/runs/other");
  std::ofstream(dir_ + "/runs/other/learner.state") << "x";
  const auto r = testing::shell("cd " + dir_ + " && " + dancerl_exe() + " dance " + song_.mp3 +
                                " --model nosuchrun --out " + dir_ + "/x");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.text,
            "dancerl: error: --model nosuchrun: no such model file and no run 'nosuchrun' (no "
            "runs/nosuchrun/learner.state; runs with a learner state in runs/: other)\n");
  EXPECT_FALSE(fs::exists(dir_ + "/x"));
}

}  // namespace
}  // namespace dancerl::cli
