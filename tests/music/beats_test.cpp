#include "core/music/beats.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/music/audio.hpp"
#include "core/music/features.hpp"
#include "tests/music/synth.hpp"

namespace dancerl::music {
namespace {

using testing::BeatScore;
using testing::DrumPattern;

constexpr double kTolerance = 2.0 / kFps;  // ±2 frames = 67 ms, the tracker's required tolerance

// Tracks `samples` and checks the required figures: ≥ 95% of the true beats found within
// ±2 frames, ≤ 5% spurious, tempo within 1%. Prints the figures.
void check(const std::string& name, const testing::Track& track, double true_bpm) {
  const auto f = compute_features(track.samples);
  ASSERT_TRUE(f) << f.error().message;
  const BeatScore s = testing::score_beats(f->beat_times_s, track.beat_times, kTolerance);
  std::printf("  %-30s %6.1f BPM -> %6.2f  found %5.1f%%  spurious %4.1f%%  mean |err| %4.1f ms\n",
              name.c_str(), true_bpm, f->tempo_bpm, 100 * s.found, 100 * s.spurious,
              1000 * s.mean_abs_error_s);
  EXPECT_GE(s.found, 0.95) << name;
  EXPECT_LE(s.spurious, 0.05) << name;
  EXPECT_NEAR(f->tempo_bpm, true_bpm, 0.01 * true_bpm) << name;
  // The one-hot column marks exactly the beats.
  EXPECT_EQ(f->values.col(kColumnBeat).sum(), static_cast<float>(f->beat_times_s.size())) << name;
}

TEST(Beats, ClickTrackAt120) {
  check("click 120", testing::click_track(120, 20, kSampleRate), 120);
}

TEST(Beats, KickSnareHatWithBassAt90And110And137) {
  for (const double bpm : {90.0, 110.0, 137.0}) {
    check("drums+bass " + std::to_string(static_cast<int>(bpm)),
          testing::drum_track({.bpm = bpm, .duration_s = 20}, kSampleRate), bpm);
  }
}

TEST(Beats, TrackStartingWithSilence) {
  check("4 s silence, drums 100",
        testing::drum_track({.bpm = 100, .duration_s = 16, .silence_s = 4}, kSampleRate), 100);
}

// Patterns that trip simple trackers: loud sixteenth hats over a weak snare (the 16th
// grid outvotes the beat), syncopated kicks, house off-beat hats, no hats at all.
DrumPattern variant(double bpm, int v) {
  DrumPattern p{.bpm = bpm, .duration_s = 15};
  p.seed = static_cast<uint32_t>(10 * bpm + v);
  switch (v) {
    case 1:
      p.hat_subdivision = 4, p.hat_gain = 0.6, p.snare_gain = 0.4;
      break;
    case 2:
      p.syncopated_kick = true, p.hat_gain = 0.8;
      break;
    case 3:
      p.silence_s = 2.5, p.chord_gain = 0.0;
      break;
    case 4:
      p.four_on_the_floor = true, p.offbeat_hats = true, p.hat_gain = 0.9;
      break;
    case 5:
      p.hat_subdivision = 4, p.hat_gain = 1.0, p.kick_gain = 0.5, p.snare_gain = 0.3;
      break;
    case 6:
      p.hat_gain = 0.0, p.bass_gain = 0.6;
      break;
    case 7:
      p.hat_subdivision = 4, p.hat_gain = 0.5, p.syncopated_kick = true, p.chord_gain = 0.4;
      break;
    default:
      break;
  }
  return p;
}

TEST(Beats, TempoSweepFrom80To140) {
  const char* names[] = {"plain",         "16th hats",  "syncopated", "silence first",
                         "four on floor", "loud 16ths", "no hats",    "16ths+synco"};
  for (int i = 0; i <= 12; ++i) {
    const double bpm = 80.0 + 5.0 * i;
    const int v = i % 8;
    check(std::to_string(static_cast<int>(bpm)) + " " + names[v],
          testing::drum_track(variant(bpm, v), kSampleRate), bpm);
  }
}

TEST(Beats, QuietNoisyAndResampledAudio) {
  auto track = testing::drum_track({.bpm = 128, .duration_s = 15}, 44100);
  const auto resampled = resample({track.samples, 44100}, kSampleRate);
  ASSERT_TRUE(resampled);
  testing::Track quiet = track;
  quiet.samples = resampled->samples;
  for (size_t i = 0; i < quiet.samples.size(); ++i) {
    // −40 dB and a deterministic hiss 20 dB under the music.
    quiet.samples[i] =
        0.01f * quiet.samples[i] + 0.001f * static_cast<float>((i * 7919 % 2001) / 1000.0 - 1.0);
  }
  check("128 at 44.1 kHz, -40 dB, hiss", quiet, 128);
}

// The tempo estimator alone, on impulse trains (no audio).
std::vector<float> impulses(int frames, double period, float strong, float weak_half = 0.0f) {
  std::vector<float> env(static_cast<size_t>(frames), 0.0f);
  for (double t = 3; t < frames; t += period) {
    env[static_cast<size_t>(std::lround(t))] = strong;
    const auto half = static_cast<size_t>(std::lround(t + period / 2));
    if (weak_half > 0 && half < env.size()) env[half] = weak_half;
  }
  return env;
}

TEST(Tempo, ImpulseTrains) {
  EXPECT_NEAR(estimate_tempo(impulses(600, 15.0, 1.0f)), 120.0, 0.6);
  // 80 BPM is 22.5 frames: the comb over multiples recovers the fractional period.
  EXPECT_NEAR(estimate_tempo(impulses(600, 22.5, 1.0f)), 80.0, 0.5);
  // 137 BPM = 13.14 frames, impulses rounded to whole frames: the estimate is within 1.5%
  // (it only seeds the tracker) and a rival 1.5-period lag (91.3 BPM) does not win; the
  // tempo fitted to the tracked beats is exact.
  const auto at137 = impulses(900, 30.0 * 60 / 137, 1.0f);
  EXPECT_NEAR(estimate_tempo(at137), 137.0, 0.015 * 137);
  EXPECT_NEAR(track_beats(at137).tempo_bpm, 137.0, 0.1);
  // Weak off-beats (eighth notes) do not double the tempo...
  EXPECT_NEAR(estimate_tempo(impulses(900, 20.0, 1.0f, 0.4f)), 90.0, 0.5);
  // ...and where the envelope cannot tell (every 10 frames alike: 90 or 180 BPM), the
  // prior takes the octave nearer 120.
  EXPECT_NEAR(estimate_tempo(impulses(900, 20.0, 1.0f, 1.0f)), 90.0, 0.5);
}

TEST(Tempo, RangeAndDegenerateInput) {
  // 50 BPM (36 frames) is below the range: the estimate is its double, 100.
  EXPECT_NEAR(estimate_tempo(impulses(900, 36.0, 1.0f)), 100.0, 0.5);
  EXPECT_EQ(estimate_tempo(std::vector<float>(900, 0.0f)), 0.0);
  EXPECT_EQ(estimate_tempo(std::vector<float>(20, 1.0f)), 0.0);  // shorter than 2 periods
  const BeatTrack none = track_beats(std::vector<float>(300, 0.0f));
  EXPECT_TRUE(none.beat_times_s.empty());
  EXPECT_EQ(none.tempo_bpm, 0.0);
}

TEST(Tracker, PlacesBeatsOnImpulsesWithSubFramePrecision) {
  // Impulses at 20.4-frame spacing (88.24 BPM); the tracker must follow the drift.
  std::vector<float> env(700, 0.0f);
  std::vector<double> truth;
  for (double t = 5.0; t < 695.0; t += 20.4) {
    const int i = static_cast<int>(std::floor(t));
    const float frac = static_cast<float>(t - i);
    env[i] += 1.0f - frac;  // split between the two frames: the parabola finds t
    env[i + 1] += frac;
    truth.push_back(t / 30.0);
  }
  const BeatTrack track = track_beats(env);
  const BeatScore s = testing::score_beats(track.beat_times_s, truth, 1.0 / 30);
  EXPECT_EQ(s.found, 1.0);
  EXPECT_EQ(s.spurious, 0.0);
  EXPECT_NEAR(track.tempo_bpm, 30.0 * 60 / 20.4, 0.1);
}

// The beats of frames [30, 90) at 30 fps are those in [1 s, 3 s), from the window's start:
// the one at 1 s is in, the one at 3 s is out.
TEST(BeatsInWindow, KeepsTheWindowsBeatsFromItsStart) {
  const std::vector<double> beats = {0.5, 1.0, 1.75, 2.999, 3.0, 4.0};
  const std::vector<double> got = beats_in_window(beats, 30, 60);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_DOUBLE_EQ(got[0], 0.0);
  EXPECT_DOUBLE_EQ(got[1], 0.75);
  EXPECT_NEAR(got[2], 1.999, 1e-12);
  EXPECT_TRUE(beats_in_window(beats, 150, 30).empty());
  EXPECT_EQ(beats_in_window(beats, 0, 30, 15.0).size(), 3u);  // [0, 2 s) at 15 fps
}

}  // namespace
}  // namespace dancerl::music
