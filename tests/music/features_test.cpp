#include "core/music/features.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "core/music/audio.hpp"
#include "core/music/onset.hpp"
#include "core/music/spectrum.hpp"
#include "tests/music/synth.hpp"

namespace dancerl::music {
namespace {

constexpr int kChromaA = 9;  // C, C#, D, D#, E, F, F#, G, G#, A

int argmax_chroma(const MusicFeatures& f, int frame) {
  int best = 0;
  for (int c = 1; c < kChromaBins; ++c) {
    if (f.values(frame, kColumnChroma + c) > f.values(frame, kColumnChroma + best)) best = c;
  }
  return best;
}

TEST(Features, ShapeAndFrameCount) {
  // 2.5 s + 100 samples: floor(38500 / 512) = 75 frames = floor(2.5 s · 30).
  const auto x = testing::tone(440.0, 2.5, kSampleRate);
  std::vector<float> y(x);
  y.resize(y.size() + 100, 0.0f);
  const auto f = compute_features(y);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->frames, 75);
  EXPECT_EQ(f->values.rows(), 75);
  EXPECT_EQ(f->values.cols(), 35);
  const auto& names = feature_column_names();
  EXPECT_EQ(names[kColumnEnvelope], "envelope");
  EXPECT_EQ(names[kColumnMfcc + 19], "mfcc_19");
  EXPECT_EQ(names[kColumnChroma + kChromaA], "chroma_A");
  EXPECT_EQ(names[kColumnOnsetPeak], "onset_peak");
  EXPECT_EQ(names[kColumnBeat], "beat");
}

TEST(Features, ToneOf440HzPutsTheChromaPeakOnA) {
  const auto f = compute_features(testing::tone(440.0, 2.0, kSampleRate));
  ASSERT_TRUE(f) << f.error().message;
  for (int i = 0; i < f->frames; ++i) {
    ASSERT_EQ(argmax_chroma(*f, i), kChromaA) << "frame " << i;
    EXPECT_FLOAT_EQ(f->values(i, kColumnChroma + kChromaA), 1.0f);  // max-normalized
  }
  // The neighbours G# and A# get the Gaussian tails of the filterbank, far below A.
  EXPECT_LT(f->values(30, kColumnChroma + kChromaA - 1), 0.2f);
  EXPECT_LT(f->values(30, kColumnChroma + kChromaA + 1), 0.2f);
}

TEST(Features, MiddleCAndEFallOnTheirPitchClasses) {
  for (const auto& [hz, pitch_class] :
       {std::pair{261.63, 0}, std::pair{329.63, 4}, std::pair{98.0, 7}}) {
    const auto f = compute_features(testing::tone(hz, 1.0, kSampleRate));
    ASSERT_TRUE(f);
    EXPECT_EQ(argmax_chroma(*f, 15), pitch_class) << hz << " Hz";
  }
}

TEST(Features, SilenceHasNoChromaNoOnsetsNoBeats) {
  std::vector<float> y(kSampleRate * 3, 0.0f);
  const auto f = compute_features(y);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->values.middleCols(kColumnChroma, kChromaBins).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(f->values.col(kColumnEnvelope).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE(f->onset_peak_frames.empty());
  EXPECT_TRUE(f->beat_times_s.empty());
}

TEST(Features, ClickOnsetPeaksFallOnTheClicksWithinOneFrame) {
  // Clicks every 0.5 s from 0.117 s: 3.5 frames past a frame centre, the worst case.
  const auto track = testing::click_track(120.0, 10.0, kSampleRate, 0.117);
  const auto f = compute_features(track.samples);
  ASSERT_TRUE(f);
  ASSERT_EQ(f->onset_peak_frames.size(), track.beat_times.size());
  int worst = 0;
  for (size_t i = 0; i < track.beat_times.size(); ++i) {
    const int click_frame = static_cast<int>(std::lround(track.beat_times[i] * kFps));
    const int d = f->onset_peak_frames[i] - click_frame;
    worst = std::max(worst, std::abs(d));
    EXPECT_LE(std::abs(d), 1) << "click at " << track.beat_times[i] << " s";
    EXPECT_EQ(f->values(f->onset_peak_frames[i], kColumnOnsetPeak), 1.0f);
  }
  std::printf("  click onset peaks: %zu of %zu clicks, worst offset %d frame(s)\n",
              f->onset_peak_frames.size(), track.beat_times.size(), worst);
  EXPECT_EQ(f->values.col(kColumnOnsetPeak).sum(), static_cast<float>(track.beat_times.size()));
}

TEST(Features, ClickOnAFrameCentreIsOnItsFrame) {
  // The envelope's latency compensation: a click exactly at frame 15 peaks at frame 15.
  const auto track = testing::click_track(60.0, 4.0, kSampleRate, 0.5);
  const auto f = compute_features(track.samples);
  ASSERT_TRUE(f);
  ASSERT_FALSE(f->onset_peak_frames.empty());
  EXPECT_EQ(f->onset_peak_frames[0], 15);
  EXPECT_EQ(f->onset_peak_frames[1], 45);
}

TEST(Features, MfccZeroIsTheScaledMeanOfTheLogMelSpectrum) {
  // For a stationary tone every frame is alike; c0 = Σ_b dB_b / sqrt(128) (DCT-II ortho).
  // A louder copy (+20 dB) raises every band by 20 dB, so c0 by 20·sqrt(128) = 226.3,
  // except where the −80 dB floor clips; the higher coefficients (shape) stay.
  const auto quiet = testing::tone(440.0, 1.0, kSampleRate, 0.05);
  const auto loud = testing::tone(440.0, 1.0, kSampleRate, 0.5);
  const auto fq = compute_features(quiet);
  const auto fl = compute_features(loud);
  ASSERT_TRUE(fq && fl);
  // Both tracks' floors sit 80 dB under their own peaks, so the spectra are alike in
  // shape and the whole matrix moves by 20 dB: c0 moves by 226.3, c1.. do not.
  EXPECT_NEAR(fl->values(15, kColumnMfcc) - fq->values(15, kColumnMfcc), 20.0 * std::sqrt(128.0),
              0.5);
  EXPECT_NEAR(fl->values(15, kColumnMfcc + 3), fq->values(15, kColumnMfcc + 3), 0.05);
}

TEST(Spectrum, SlaneyMelScale) {
  EXPECT_DOUBLE_EQ(hz_to_mel(1000.0), 15.0);          // the knee of Slaney's scale
  EXPECT_NEAR(hz_to_mel(200.0), 3.0, 1e-12);          // linear part: f / (200/3)
  EXPECT_NEAR(hz_to_mel(6400.0), 15.0 + 27.0, 1e-9);  // log part: 27 mels per ×6.4
  EXPECT_NEAR(mel_to_hz(hz_to_mel(4321.0)), 4321.0, 1e-9);
  // Slaney normalization: each triangle has unit area in Hz, so its weights sum to
  // 1 / (bin spacing) = 2048 / 15360 (within a few percent for bands many bins wide).
  const auto& filters = spectral_filters();
  const double bin_hz = static_cast<double>(kSampleRate) / kFftSize;
  for (const int band : {40, 80, 127}) {
    EXPECT_NEAR(filters.mel.row(band).sum() * bin_hz, 1.0, 0.03) << "band " << band;
  }
}

TEST(Features, TooShortInputIsAnError) {
  const std::vector<float> y(100, 0.0f);
  const auto f = compute_features(y);
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("less than one frame"), std::string::npos);
}

TEST(Features, ThirtySecondsTakeWellUnder100Ms) {
  const auto track = testing::drum_track({.bpm = 120, .duration_s = 30}, kSampleRate);
  double best_ms = 1e9;
  for (int run = 0; run < 3; ++run) {
    timespec a{}, b{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
    const auto f = compute_features(track.samples);
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
    ASSERT_TRUE(f);
    best_ms = std::min(best_ms, (b.tv_sec - a.tv_sec) * 1e3 + (b.tv_nsec - a.tv_nsec) / 1e6);
  }
  std::printf("  features of 30 s: %.1f ms of CPU\n", best_ms);
  EXPECT_LT(best_ms, 100.0);
}

}  // namespace
}  // namespace dancerl::music
