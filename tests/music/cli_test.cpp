// Runs the dancerl binary (DANCERL_EXE) on files the test writes.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "core/music/audio.hpp"
#include "tests/music/synth.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::music {
namespace {

namespace fs = std::filesystem;

using dancerl::testing::SplitResult;

class MusicCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_music_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // stdout and stderr apart: stdout is parsed as JSON / CSV, errors must be alone on stderr.
  SplitResult dancerl(const std::string& args) const {
    return dancerl::testing::run_dancerl_split(args, dir_);
  }
  fs::path dir_;
};

TEST_F(MusicCli, FeaturesJson) {
  const std::string wav = (dir_ / "drums.wav").string();
  const auto track = testing::drum_track({.bpm = 120, .duration_s = 4}, 22050);
  ASSERT_TRUE(write_wav(wav, track.samples, 22050));
  const SplitResult r = dancerl("music features '" + wav + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sample_rate"], 15360);
  EXPECT_EQ(j["fps"], 30);
  EXPECT_EQ(j["frames"], 120);  // floor(4 s · 30)
  ASSERT_EQ(j["columns"].size(), 35u);
  EXPECT_EQ(j["columns"][0], "envelope");
  EXPECT_EQ(j["columns"][34], "beat");
  ASSERT_EQ(j["data"].size(), 120u);
  EXPECT_EQ(j["data"][0].size(), 35u);
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(MusicCli, FeaturesCsvHasAHeaderAndOneRowPerFrame) {
  const std::string wav = (dir_ / "tone.wav").string();
  ASSERT_TRUE(write_wav(wav, testing::tone(440.0, 1.0, 15360), 15360));
  const SplitResult r = dancerl("music features '" + wav + "' --csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("frame,time_s,envelope,mfcc_0,", 0), 0u) << header;
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 30);
}

TEST_F(MusicCli, BeatsJson) {
  const std::string wav = (dir_ / "click.wav").string();
  ASSERT_TRUE(write_wav(wav, testing::click_track(120, 8, 22050).samples, 22050));
  const SplitResult r = dancerl("music beats '" + wav + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["tempo_bpm"].get<double>(), 120.0, 0.5);
  EXPECT_EQ(j["beats"], 16);
  EXPECT_NEAR(j["beat_times_s"][1].get<double>(), 0.5, 0.034);
}

TEST_F(MusicCli, MissingFileIsOneLineOnStderrAndNonZeroExit) {
  const std::string missing = (dir_ / "missing.wav").string();
  for (const std::string sub : {"features", "beats"}) {
    const SplitResult r = dancerl("music " + sub + " '" + missing + "' --json");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err, "dancerl: error: " + missing + ": no such file\n");
  }
}

TEST_F(MusicCli, TruncatedWavIsOneLineOnStderr) {
  const std::string wav = (dir_ / "cut.wav").string();
  ASSERT_TRUE(write_wav(wav, testing::tone(440.0, 1.0, 8000), 8000));
  fs::resize_file(wav, 1000);
  const SplitResult r = dancerl("music beats '" + wav + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // exactly one line
  EXPECT_NE(r.err.find(wav + ": truncated"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dancerl::music
