#include "core/music/audio.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "core/music/fft.hpp"
#include "tests/music/synth.hpp"

namespace dancerl::music {
namespace {

namespace fs = std::filesystem;

class AudioFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_audio_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// Writes 16-bit FLAC through libsndfile (the library under test only reads FLAC).
void write_flac(const std::string& path, const std::vector<float>& samples, int rate) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = 1;
  info.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  ASSERT_NE(f, nullptr) << sf_strerror(nullptr);
  sf_writef_float(f, samples.data(), static_cast<sf_count_t>(samples.size()));
  sf_close(f);
}

// The frequency of the strongest bin of a 2048-point spectrum, refined by the parabola
// through the log magnitudes of it and its neighbours (Hann window).
double dominant_hz(const std::vector<float>& x, int rate, size_t start) {
  constexpr int n = 2048;
  std::vector<float> frame(n);
  for (int t = 0; t < n; ++t) {
    frame[t] =
        x[start + t] * static_cast<float>(0.5 - 0.5 * std::cos(2 * std::numbers::pi * t / n));
  }
  const RealFft fft(n);
  std::vector<std::complex<float>> y(fft.bins());
  fft.forward(frame, y);
  int best = 1;
  for (int k = 1; k + 1 < fft.bins(); ++k) {
    if (std::abs(y[k]) > std::abs(y[best])) best = k;
  }
  const double a = std::log(std::abs(y[best - 1])), b = std::log(std::abs(y[best])),
               c = std::log(std::abs(y[best + 1]));
  return (best + 0.5 * (a - c) / (a - 2 * b + c)) * rate / n;
}

TEST_F(AudioFiles, WavRoundTripsWithin16BitQuantization) {
  const auto tone = testing::tone(440.0, 0.5, 22050, 0.8);
  ASSERT_TRUE(write_wav(path("a.wav"), tone, 22050));
  EXPECT_EQ(fs::file_size(path("a.wav")), 44 + 2 * tone.size());  // canonical header + PCM
  const auto audio = decode_audio(path("a.wav"));
  ASSERT_TRUE(audio) << audio.error().message;
  EXPECT_EQ(audio->sample_rate, 22050);
  ASSERT_EQ(audio->samples.size(), tone.size());
  double worst = 0.0;
  for (size_t i = 0; i < tone.size(); ++i)
    worst = std::max(worst, double(std::abs(audio->samples[i] - tone[i])));
  // Rounding (0.5/32767) plus libsndfile's 1/32768 read scale (0.8·3e-5).
  EXPECT_LT(worst, 6e-5);
}

TEST_F(AudioFiles, StereoIsMixedToMono) {
  std::vector<float> stereo;
  for (int i = 0; i < 1000; ++i) {
    stereo.push_back(0.5f);   // left
    stereo.push_back(-0.1f);  // right
  }
  ASSERT_TRUE(write_wav(path("s.wav"), stereo, 16000, 2));
  const auto audio = decode_audio(path("s.wav"));
  ASSERT_TRUE(audio) << audio.error().message;
  ASSERT_EQ(audio->samples.size(), 1000u);
  EXPECT_NEAR(audio->samples[500], 0.2f, 1e-4);
}

TEST_F(AudioFiles, FlacAndWavDecodeTheSameSignal) {
  const auto track = testing::drum_track({.bpm = 100, .duration_s = 2.0}, 22050);
  ASSERT_TRUE(write_wav(path("d.wav"), track.samples, 22050));
  write_flac(path("d.flac"), track.samples, 22050);
  const auto wav = decode_audio(path("d.wav"));
  const auto flac = decode_audio(path("d.flac"));
  ASSERT_TRUE(wav) << wav.error().message;
  ASSERT_TRUE(flac) << flac.error().message;
  ASSERT_EQ(wav->samples.size(), flac->samples.size());
  double worst = 0.0;
  for (size_t i = 0; i < wav->samples.size(); ++i) {
    worst = std::max(worst, double(std::abs(wav->samples[i] - flac->samples[i])));
  }
  EXPECT_LT(worst, 1.0 / 16384);  // both 16-bit: at most a rounding step apart
}

TEST(Resample, KeepsAToneFrequencyAndTheDuration) {
  const Audio in{testing::tone(1000.0, 1.0, 44100), 44100};
  const auto out = resample(in, kSampleRate);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(out->sample_rate, kSampleRate);
  EXPECT_NEAR(static_cast<double>(out->samples.size()), kSampleRate, 2.0);
  const double hz = dominant_hz(out->samples, kSampleRate, 4000);
  EXPECT_NEAR(hz, 1000.0, 0.5);
  // The amplitude survives too (the tone is far inside the pass band).
  float peak = 0.0f;
  for (size_t i = 2000; i < 12000; ++i) peak = std::max(peak, std::abs(out->samples[i]));
  EXPECT_NEAR(peak, 0.5f, 0.01f);
}

TEST_F(AudioFiles, MissingFileNamesTheFile) {
  const auto audio = decode_audio(path("nope.wav"));
  ASSERT_FALSE(audio);
  EXPECT_EQ(audio.error().message, path("nope.wav") + ": no such file");
}

TEST_F(AudioFiles, GarbageBytesAreNotAudio) {
  std::ofstream(path("g.wav")) << "this is not a wave file, just some text\n";
  const auto audio = decode_audio(path("g.wav"));
  ASSERT_FALSE(audio);
  EXPECT_EQ(audio.error().message.rfind(path("g.wav") + ": not a readable audio file", 0), 0u)
      << audio.error().message;
}

TEST_F(AudioFiles, EmptyFileIsZeroLength) {
  std::ofstream(path("e.wav")).close();
  const auto audio = decode_audio(path("e.wav"));
  ASSERT_FALSE(audio);
  EXPECT_NE(audio.error().message.find("zero length"), std::string::npos) << audio.error().message;
}

TEST_F(AudioFiles, TruncatedWavIsCaught) {
  // libsndfile alone would read the 1000 frames that are left without complaint.
  const auto tone = testing::tone(440.0, 1.0, 8000);
  ASSERT_TRUE(write_wav(path("t.wav"), tone, 8000));
  fs::resize_file(path("t.wav"), 44 + 2000);
  const auto audio = decode_audio(path("t.wav"));
  ASSERT_FALSE(audio);
  EXPECT_EQ(
      audio.error().message,
      path("t.wav") + ": truncated: the data chunk declares 16000 bytes but the file holds 2000");
}

TEST_F(AudioFiles, TruncatedFlacIsCaught) {
  write_flac(path("t.flac"), testing::tone(440.0, 2.0, 22050), 22050);
  fs::resize_file(path("t.flac"), fs::file_size(path("t.flac")) / 2);
  const auto audio = decode_audio(path("t.flac"));
  ASSERT_FALSE(audio);
  EXPECT_EQ(audio.error().message.rfind(path("t.flac") + ": truncated: read ", 0), 0u)
      << audio.error().message;
}

TEST_F(AudioFiles, AbsurdSampleRateIsRejected) {
  // A valid WAV whose header claims 7 Hz (patched in place: byte 24 is the rate).
  ASSERT_TRUE(write_wav(path("r.wav"), testing::tone(440.0, 0.1, 8000), 8000));
  {
    std::fstream f(path("r.wav"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(24);
    const unsigned char rate[4] = {7, 0, 0, 0};
    f.write(reinterpret_cast<const char*>(rate), 4);
  }
  const auto audio = decode_audio(path("r.wav"));
  ASSERT_FALSE(audio);
  EXPECT_EQ(audio.error().message.rfind(path("r.wav") + ": absurd sample rate 7 Hz", 0), 0u)
      << audio.error().message;
}

TEST_F(AudioFiles, LoadMusicResamplesToTheAnalysisRate) {
  ASSERT_TRUE(write_wav(path("m.wav"), testing::tone(440.0, 1.0, 44100), 44100));
  const auto audio = load_music(path("m.wav"));
  ASSERT_TRUE(audio) << audio.error().message;
  EXPECT_EQ(audio->sample_rate, kSampleRate);
  EXPECT_NEAR(audio->duration_s(), 1.0, 1e-3);
}

TEST_F(AudioFiles, WriteWavRejectsBadArguments) {
  const std::vector<float> odd(3, 0.0f);
  const auto bad_channels = write_wav(path("x.wav"), odd, 8000, 2);
  ASSERT_FALSE(bad_channels);
  EXPECT_NE(bad_channels.error().message.find(path("x.wav")), std::string::npos);
  EXPECT_FALSE(write_wav(path("x.wav"), odd, 10, 1));
  EXPECT_FALSE(fs::exists(path("x.wav")));
}

}  // namespace
}  // namespace dancerl::music
