// One corpus track as WAV, MP3 and OGG Vorbis (encoded by ffmpeg from the WAV) gives the
// same beats and, within the lossy codecs' difference, the same features: every command
// that takes music decodes it through core/music's decode_audio (libsndfile 1.2: mpg123 for
// MP3, libvorbis for OGG). Skipped when ffmpeg is missing.
//
// Measured (track 0 of the default corpus, 32 s, 22050 Hz mono; MP3 libmp3lame 192 kb/s,
// OGG libvorbis q5): 69 beats in each, every one on the WAV's frame, the same tempo (124.99
// BPM); the decoded lengths equal the WAV's to the sample (752346: mpg123 honours the LAME
// tag's encoder delay and padding). The decoder's difference in the features, per
// column group, as the mean |difference| over the frames over that group's spread (standard
// deviation) in the WAV: MP3 envelope 0.0004, MFCC 0.0043, chroma 0.0006; OGG 0.024, 0.028,
// 0.013. The bounds below are 2-3 times those.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/music/audio.hpp"
#include "core/music/features.hpp"
#include "synthesis/corpus.hpp"
#include "synthesis/music_synth.hpp"

namespace dancerl::music {
namespace {

namespace fs = std::filesystem;

bool have_ffmpeg() {
  return std::system("ffmpeg -version > /dev/null 2>&1") == 0;
}

// Mean |a - b| over the frames and columns [first, first + count), over the columns'
// standard deviation in `a` (the reference).
double relative_difference(const FeatureMatrix& a, const FeatureMatrix& b, int first, int count) {
  const Eigen::Index rows = std::min(a.rows(), b.rows());
  const auto ref = a.topRows(rows).middleCols(first, count).cast<double>();
  const auto other = b.topRows(rows).middleCols(first, count).cast<double>();
  const double diff = (ref - other).cwiseAbs().mean();
  const double mean = ref.mean();
  const double spread = std::sqrt((ref.array() - mean).square().mean());
  return diff / spread;
}

class MusicFormats : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg is not installed";
    dir_ = fs::temp_directory_path() / ("dancerl_formats_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const corpus::CorpusConfig config;  // the default corpus's first track
    const auto spec = corpus::make_track_spec(config.seed, 0, corpus::kStyles[0]);
    wav_ = (dir_ / "track.wav").string();
    ASSERT_TRUE(
        write_wav(wav_, corpus::synthesize_track(spec, config.sample_rate), config.sample_rate));
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // ffmpeg -i track.wav <codec args> track.<ext>
  std::string encode(const std::string& ext, const std::string& codec) const {
    const std::string out = (dir_ / ("track." + ext)).string();
    const std::string cmd =
        "ffmpeg -y -loglevel error -i '" + wav_ + "' " + codec + " '" + out + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return out;
  }

  void expect_same_music(const std::string& path, double max_envelope, double max_mfcc,
                         double max_chroma) const {
    const auto wav_audio = decode_audio(wav_);
    const auto audio = decode_audio(path);
    ASSERT_TRUE(wav_audio) << wav_audio.error().message;
    ASSERT_TRUE(audio) << audio.error().message;
    EXPECT_EQ(audio->sample_rate, wav_audio->sample_rate);
    EXPECT_EQ(audio->samples.size(), wav_audio->samples.size()) << path;

    const auto reference = load_music_features(wav_);
    const auto f = load_music_features(path);
    ASSERT_TRUE(reference) << reference.error().message;
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_EQ(f->beat_times_s.size(), reference->beat_times_s.size()) << path;
    int worst_frames = 0;
    for (size_t i = 0; i < f->beat_times_s.size(); ++i) {
      const long a = std::lround(reference->beat_times_s[i] * kFps);
      const long b = std::lround(f->beat_times_s[i] * kFps);
      worst_frames = std::max(worst_frames, static_cast<int>(std::labs(a - b)));
    }
    EXPECT_LE(worst_frames, 1) << path;
    EXPECT_NEAR(f->tempo_bpm, reference->tempo_bpm, 0.5) << path;

    const double envelope = relative_difference(reference->values, f->values, kColumnEnvelope, 1);
    const double mfcc = relative_difference(reference->values, f->values, kColumnMfcc, kMfccCount);
    const double chroma = relative_difference(reference->values, f->values, kColumnChroma, 12);
    std::printf(
        "  %s: %zu samples (WAV %zu), %zu beats, worst beat %d frames off, tempo %.2f vs "
        "%.2f BPM; mean |diff| / spread: envelope %.4f, mfcc %.4f, chroma %.4f\n",
        fs::path(path).filename().c_str(), audio->samples.size(), wav_audio->samples.size(),
        f->beat_times_s.size(), worst_frames, f->tempo_bpm, reference->tempo_bpm, envelope, mfcc,
        chroma);
    EXPECT_LT(envelope, max_envelope) << path;
    EXPECT_LT(mfcc, max_mfcc) << path;
    EXPECT_LT(chroma, max_chroma) << path;
  }

  fs::path dir_;
  std::string wav_;
};

TEST_F(MusicFormats, Mp3GivesTheWavsBeatsAndFeatures) {
  expect_same_music(encode("mp3", "-c:a libmp3lame -b:a 192k"), 0.002, 0.01, 0.002);
}

TEST_F(MusicFormats, OggGivesTheWavsBeatsAndFeatures) {
  expect_same_music(encode("ogg", "-c:a libvorbis -q:a 5"), 0.05, 0.06, 0.03);
}

TEST_F(MusicFormats, FlacIsLossless) {
  const std::string flac = encode("flac", "-c:a flac");
  const auto a = decode_audio(wav_);
  const auto b = decode_audio(flac);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->samples.size(), b->samples.size());
  for (size_t i = 0; i < a->samples.size(); ++i) ASSERT_EQ(a->samples[i], b->samples[i]) << i;
}

TEST_F(MusicFormats, WriteAsWavKeepsTheDecodedSamples) {
  const std::string mp3 = encode("mp3", "-c:a libmp3lame -b:a 192k");
  const std::string back = (dir_ / "back.wav").string();
  ASSERT_TRUE(write_as_wav(mp3, back));
  const auto decoded = decode_audio(mp3);
  const auto written = decode_audio(back);
  ASSERT_TRUE(decoded && written);
  ASSERT_EQ(decoded->samples.size(), written->samples.size());
  for (size_t i = 0; i < decoded->samples.size(); i += 97)  // 16-bit rounding: 1/32767
    ASSERT_NEAR(decoded->samples[i], written->samples[i], 1.0 / 32767) << i;
}

TEST(MusicFormatErrors, OneLineForAFileNoDecoderReads) {
  const fs::path bad =
      fs::temp_directory_path() / ("dancerl_bad_" + std::to_string(::getpid()) + ".mp3");
  {
    std::FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("not music at all, only text\n", f);
    std::fclose(f);
  }
  const auto audio = decode_audio(bad.string());
  const auto checked = check_audio(bad.string());
  fs::remove(bad);
  ASSERT_FALSE(audio);
  ASSERT_FALSE(checked);
  EXPECT_EQ(audio.error().message, checked.error().message);
  EXPECT_EQ(audio.error().message, bad.string() +
                                       ": not a readable audio file (WAV, FLAC, OGG, MP3 are "
                                       "read; libsndfile: Format not recognised.)");
}

}  // namespace
}  // namespace dancerl::music
