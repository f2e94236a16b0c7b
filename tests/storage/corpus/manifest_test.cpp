#include "storage/corpus/manifest.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/synthesis/checks.hpp"

namespace dancerl::corpus {
namespace {

// A small corpus whose files exist (empty): two tracks, three clips.
Corpus small_corpus(const std::string& dir) {
  Corpus c;
  c.dir = dir;
  c.generator_version = std::string(kGeneratorVersion);
  c.seed = 18446744073709551557ull;  // needs all 64 bits
  c.artifact_share = 0.15;
  for (int t = 0; t < 2; ++t) {
    TrackInfo track;
    track.id = "t0" + std::to_string(t);
    track.file = "music/" + track.id + ".wav";
    track.style = t == 0 ? "house" : "latin";
    track.bpm = 124;
    track.duration_s = 30.4;
    track.key = "A minor";
    track.sample_rate = 22050;
    track.first_beat_s = 0.2;
    track.beat_times_s = {0.2, 0.683871, 1.167742};
    track.split = t == 0 ? Split::kTrain : Split::kTest;
    c.tracks.push_back(track);
  }
  for (int k = 0; k < 3; ++k) {
    ClipInfo clip;
    clip.id = "clip" + std::to_string(k);
    clip.track = k < 2 ? "t00" : "t01";
    clip.dancer = "d" + std::to_string(k);
    clip.file = "motions/" + clip.id + ".motion";
    clip.frames = 900;
    if (k == 1) clip.artifacts.push_back({std::string(kFloating), "body", "", 100, 133, 0.3});
    if (k == 2)
      clip.artifacts.push_back({std::string(kArmThroughBody), "left_arm", "head", 10, 40, 1});
    clip.moves.push_back({"bounce", 0, 900, true});
    c.clips.push_back(clip);
  }
  std::filesystem::create_directories(std::filesystem::path(dir) / "music");
  std::filesystem::create_directories(std::filesystem::path(dir) / "motions");
  for (const auto& t : c.tracks) std::ofstream(c.track_path(t)).put('x');
  for (const auto& k : c.clips) std::ofstream(c.clip_path(k)).put('x');
  return c;
}

std::string manifest_text(const std::string& dir) {
  std::ifstream in(dir + "/manifest.json");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void rewrite(const std::string& dir, const std::string& from, const std::string& to) {
  std::string text = manifest_text(dir);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  std::ofstream(dir + "/manifest.json") << text;
}

TEST(Manifest, RoundTrips) {
  const testing::TempDir dir_tmp("manifest_roundtrip");
  const std::string& dir = dir_tmp.path();
  const Corpus c = small_corpus(dir);
  ASSERT_TRUE(write_manifest(c, dir));
  const auto loaded = load_corpus(dir);
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->seed, c.seed);
  EXPECT_EQ(loaded->generator_version, c.generator_version);
  ASSERT_EQ(loaded->tracks.size(), 2u);
  EXPECT_EQ(loaded->tracks[1].split, Split::kTest);
  EXPECT_EQ(loaded->tracks[0].beat_times_s, c.tracks[0].beat_times_s);
  EXPECT_EQ(loaded->tracks[0].key, "A minor");
  ASSERT_EQ(loaded->clips.size(), 3u);
  ASSERT_EQ(loaded->clips[2].artifacts.size(), 1u);
  EXPECT_EQ(loaded->clips[2].artifacts[0].target, "head");
  EXPECT_EQ(loaded->clips[1].artifacts[0].end_frame, 133);
  EXPECT_TRUE(loaded->clips[0].moves[0].mirrored);
  EXPECT_EQ(loaded->split_tracks(Split::kTest), std::vector<std::string>{"t01"});
  // The same content gives the same bytes.
  const std::string first = manifest_text(dir);
  ASSERT_TRUE(write_manifest(*loaded, dir));
  EXPECT_EQ(manifest_text(dir), first);
}

TEST(Manifest, ErrorsNameTheFileAndTheField) {
  const testing::TempDir dir_tmp("manifest_errors");
  const std::string& dir = dir_tmp.path();
  const Corpus c = small_corpus(dir);
  const std::string file = dir + "/manifest.json";
  const auto expect_error = [&](const std::string& from, const std::string& to,
                                const std::string& says) {
    ASSERT_TRUE(write_manifest(c, dir));
    rewrite(dir, from, to);
    const auto loaded = load_corpus(dir);
    ASSERT_FALSE(loaded) << "after replacing " << from;
    EXPECT_NE(loaded.error().message.find(file), std::string::npos) << loaded.error().message;
    EXPECT_NE(loaded.error().message.find(says), std::string::npos) << loaded.error().message;
    EXPECT_EQ(loaded.error().message.find('\n'), std::string::npos) << "one line";
  };
  expect_error("\"bpm\": 124.0", "\"bpm\": \"fast\"", "tracks[0].bpm: not a number");
  expect_error("\"bpm\": 124.0", "\"bpm\": -1", "tracks[0].bpm: must be > 0");
  expect_error("\"split\": \"test\"", "\"split\": \"dev\"", "tracks[1].split");
  expect_error("\"frames\": 900", "\"frames\": 9.5", "clips[0].frames: not an integer");
  expect_error("\"track\": \"t01\"", "\"track\": \"t99\"", "clips[2].track: unknown track t99");
  expect_error("\"type\": \"floating\"", "\"type\": \"wobble\"", "unknown artifact type");
  expect_error("\"end_frame\": 133", "\"end_frame\": 1000", "not inside the clip");
  expect_error("\"tracks\"", "\"trax\"", "manifest.tracks: missing");
  expect_error("\"clips\": [", "\"clips\": [}", "not valid JSON");
  expect_error("\"motions/clip1.motion\"", "\"motions/none.motion\"", "none.motion does not exist");
  std::filesystem::remove(file);
  const auto missing = load_corpus(dir);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("manifest.json"), std::string::npos);
}

TEST(Manifest, WindowsCoverTheSplitsClipsAt5sEvery0_5s) {
  const testing::TempDir dir_tmp("manifest_windows");
  const std::string& dir = dir_tmp.path();
  const Corpus c = small_corpus(dir);
  const auto train = windows(c, Split::kTrain);
  const auto test = windows(c, Split::kTest);
  // (900 - 150) / 15 + 1 = 51 windows per clip; two train clips, one test clip.
  EXPECT_EQ(train.size(), 102u);
  EXPECT_EQ(test.size(), 51u);
  EXPECT_EQ(train.back().start_frame, 750);
  for (const Window& w : test) EXPECT_EQ(c.clips[static_cast<size_t>(w.clip)].track, "t01");
  WindowOptions clean;
  clean.include_artifact_clips = false;
  EXPECT_EQ(windows(c, Split::kTrain, clean).size(), 51u);
  const CorpusSummary s = summarize(c);
  EXPECT_EQ(s.clips_with_artifacts, 2);
  EXPECT_EQ(s.train_windows, 102);
  EXPECT_EQ(s.tracks_per_style.size(), 2u);
  EXPECT_EQ(s.artifacts_per_type.size(), 2u);
}

}  // namespace
}  // namespace dancerl::corpus
