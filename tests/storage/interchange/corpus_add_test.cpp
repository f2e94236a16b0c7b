// add_clip_to_corpus: through storage/corpus's manifest API, into a new corpus and then an
// existing one; the result loads with load_corpus and yields training windows.
#include "storage/interchange/corpus_add.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

// Clicks (a decaying 1 kHz burst) every 60 / bpm s.
std::string write_click_track(const std::string& path, double seconds, double bpm) {
  const int rate = 22050;
  std::vector<float> samples(static_cast<size_t>(seconds * rate));
  const double period = 60.0 / bpm;
  for (size_t i = 0; i < samples.size(); ++i) {
    const double t = static_cast<double>(i) / rate;
    const double since = std::fmod(t, period);
    samples[i] = static_cast<float>(0.8 * std::exp(-since / 0.02) *
                                    std::sin(2 * std::numbers::pi * 1000 * t));
  }
  EXPECT_TRUE(music::write_wav(path, samples, rate));
  return path;
}

TEST(CorpusAdd, NewCorpusThenAnotherClipAndLoads) {
  const std::string dir = testing::temp_dir("corpus_add");
  const std::string music = write_click_track(dir + "/clicks.wav", 8.0, 120.0);
  const std::string corpus_dir = dir + "/corpus";
  const auto first = add_clip_to_corpus(corpus_dir, testing::varied_motion(240),
                                        {.clip_id = "capture_1", .music_wav = music});
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_TRUE(first->new_corpus);
  EXPECT_EQ(first->frames, 240);
  EXPECT_EQ(first->windows, 7);  // (240 - 150) / 15 + 1
  EXPECT_NEAR(first->tempo_bpm, 120.0, 2.0);
  EXPECT_NEAR(first->music_s, 8.0, 1e-3);

  // A 60 fps clip goes in at 30 fps, in the test split.
  const auto second = add_clip_to_corpus(
      corpus_dir, testing::varied_motion(601, 60.0),
      {.clip_id = "capture_2", .music_wav = music, .split = corpus::Split::kTest});
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_FALSE(second->new_corpus);
  EXPECT_EQ(second->frames, 301);

  const auto loaded = corpus::load_corpus(corpus_dir);
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->clips.size(), 2u);
  ASSERT_EQ(loaded->tracks.size(), 2u);
  EXPECT_EQ(loaded->clips[0].id, "capture_1");
  EXPECT_EQ(loaded->clips[1].frames, 301);
  EXPECT_EQ(loaded->tracks[1].split, corpus::Split::kTest);
  EXPECT_FALSE(loaded->tracks[0].beat_times_s.empty());
  const auto clip = motion::read_motion(loaded->clip_path(loaded->clips[1]));
  ASSERT_TRUE(clip) << clip.error().message;
  EXPECT_EQ(clip->fps, 30.0);
  EXPECT_EQ(corpus::windows(*loaded, corpus::Split::kTrain).size(), 7u);
}

TEST(CorpusAdd, Errors) {
  const std::string dir = testing::temp_dir("corpus_add_errors");
  const std::string music = write_click_track(dir + "/clicks.wav", 6.0, 100.0);
  const std::string corpus_dir = dir + "/corpus";
  const motion::Motion m = testing::varied_motion(60);
  ASSERT_TRUE(add_clip_to_corpus(corpus_dir, m, {.clip_id = "a", .music_wav = music}));
  const auto again = add_clip_to_corpus(corpus_dir, m, {.clip_id = "a", .music_wav = music});
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().message, corpus_dir + "/manifest.json: a clip 'a' already exists");
  const auto no_music = add_clip_to_corpus(corpus_dir, m, {.clip_id = "b"});
  ASSERT_FALSE(no_music);
  EXPECT_NE(no_music.error().message.find("needs its music"), std::string::npos);
  const auto bad_id = add_clip_to_corpus(corpus_dir, m, {.clip_id = "../x", .music_wav = music});
  ASSERT_FALSE(bad_id);
  EXPECT_NE(bad_id.error().message.find("'../x'"), std::string::npos);
  const auto missing =
      add_clip_to_corpus(corpus_dir, m, {.clip_id = "c", .music_wav = dir + "/none.wav"});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find(dir + "/none.wav"), std::string::npos);
  // Nothing of the failed calls reached the manifest.
  const auto loaded = corpus::load_corpus(corpus_dir);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->clips.size(), 1u);
}

}  // namespace
}  // namespace dancerl::interchange
