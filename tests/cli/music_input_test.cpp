// Every command that takes music reads WAV, FLAC, OGG and MP3 through core/music's decoder,
// and a file that none of them reads gets the same one line from each command.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/motion/motion_file.hpp"
#include "tests/cli/song.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::cli {
namespace {

namespace fs = std::filesystem;
using dancerl::testing::dancerl_exe;

class MusicInput : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!testing::have("ffmpeg")) GTEST_SKIP() << "ffmpeg is not installed";
    dir_ =
        (fs::temp_directory_path() / ("dancerl_music_in_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
    song_ = testing::make_song(dir_, 6.0);
    ASSERT_FALSE(song_.mp3.empty());
    ASSERT_FALSE(song_.ogg.empty());
    // Two seconds of standing: enough for render, export and score.
    ASSERT_TRUE(motion::write_motion(dir_ + "/still.motion",
                                     motion::rest_motion(60, motion::make_skeleton())));
  }
  void TearDown() override {
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  testing::Output dancerl(const std::string& args) const {
    return testing::shell(dancerl_exe() + " " + args);
  }
  std::string dir_;
  testing::Song song_;
};

TEST_F(MusicInput, RenderExportScoreAndBeatsTakeMp3AndOgg) {
  for (const std::string& song : {song_.mp3, song_.ogg}) {
    SCOPED_TRACE(song);
    const auto render = dancerl("render " + dir_ + "/still.motion --out " + dir_ +
                                "/still.mp4 --music " + song + " --width 160 --height 120");
    ASSERT_EQ(render.exit_code, 0) << render.text;
    EXPECT_NE(render.text.find("with music"), std::string::npos) << render.text;

    const auto exported =
        dancerl("export " + dir_ + "/still.motion --out " + dir_ + "/still.glb --music " + song);
    ASSERT_EQ(exported.exit_code, 0) << exported.text;
    // FLAC / OGG / MP3 beside the export become a WAV that any tool reads.
    const auto wav = dancerl("music beats " + dir_ + "/still.wav --json");
    ASSERT_EQ(wav.exit_code, 0) << wav.text;

    const auto score = dancerl("score " + dir_ + "/still.motion --json --music " + song);
    ASSERT_EQ(score.exit_code, 0) << score.text;
    EXPECT_GT(nlohmann::json::parse(score.text)["beats"].get<int>(), 0);

    const auto beats = dancerl("music beats " + song + " --json");
    ASSERT_EQ(beats.exit_code, 0) << beats.text;
    const auto from_wav = dancerl("music beats " + song_.wav + " --json");
    const auto a = nlohmann::json::parse(beats.text)["beat_frames"].get<std::vector<int>>();
    const auto b = nlohmann::json::parse(from_wav.text)["beat_frames"].get<std::vector<int>>();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_LE(std::abs(a[i] - b[i]), 1) << i;
  }
}

TEST_F(MusicInput, AnUnreadableSongIsTheSameLineEverywhere) {
  const std::string bad = dir_ + "/notes.mp3";
  std::ofstream(bad) << "these are notes about a song, not the song\n";
  const std::string expected =
      "dancerl: error: " + bad +
      ": not a readable audio file (WAV, FLAC, OGG, MP3 are read; libsndfile: Format not "
      "recognised.)\n";
  const std::string motion = dir_ + "/still.motion";
  const std::string base = std::string(DANCERL_SOURCE_DIR) + "/models/base-small.ckpt";
  for (const std::string& args :
       {"music features " + bad, "music beats " + bad, "score " + motion + " --music " + bad,
        "render " + motion + " --out " + dir_ + "/x.mp4 --music " + bad,
        "export " + motion + " --out " + dir_ + "/x.glb --music " + bad,
        "generate --ckpt " + base + " --music " + bad + " --out " + dir_ + "/x.motion",
        "dance " + bad + " --out " + dir_ + "/x"}) {
    const auto r = dancerl(args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_EQ(r.text, expected) << args;
  }
  EXPECT_FALSE(fs::exists(dir_ + "/x.mp4"));
  EXPECT_FALSE(fs::exists(dir_ + "/x.glb"));
  EXPECT_FALSE(fs::exists(dir_ + "/x"));
}

}  // namespace
}  // namespace dancerl::cli
