#include "synthesis/music_synth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace dancerl::corpus {
namespace {

double rms(const std::vector<float>& x, double t0, double t1, int sr) {
  const auto a = static_cast<size_t>(std::max(0.0, t0 * sr));
  const auto b = std::min(x.size(), static_cast<size_t>(std::max(0.0, t1 * sr)));
  double s = 0;
  for (size_t i = a; i < b; ++i) s += double(x[i]) * x[i];
  return b > a ? std::sqrt(s / double(b - a)) : 0.0;
}

TEST(MusicSynth, TrackSpecsStayInTheirStylesRanges) {
  std::set<double> tempi;
  for (int i = 0; i < 60; ++i) {
    const Style style = kStyles[static_cast<size_t>(i % kNumStyles)];
    const TrackSpec s = make_track_spec(1, i, style);
    const TempoRange r = tempo_range(style);
    EXPECT_GE(s.bpm, r.min_bpm);
    EXPECT_LE(s.bpm, r.max_bpm);
    EXPECT_GE(s.bpm, 80);
    EXPECT_LE(s.bpm, 140);
    EXPECT_GE(s.duration_s, 20.0);
    EXPECT_LE(s.duration_s, 40.0);
    EXPECT_GE(s.key_root, 0);
    EXPECT_LE(s.key_root, 11);
    const auto beats = beat_times_s(s);
    ASSERT_EQ(beats.size(), static_cast<size_t>(4 * s.bars + 1));
    EXPECT_DOUBLE_EQ(beats.front(), s.first_beat_s);
    EXPECT_NEAR(beats[1] - beats[0], 60.0 / s.bpm, 1e-12);
    EXPECT_LT(beats.back(), s.duration_s - 1.0);
    tempi.insert(s.bpm);
  }
  EXPECT_GT(tempi.size(), 20u);
  EXPECT_EQ(make_track_spec(1, 3, Style::kFunk).seed, make_track_spec(1, 3, Style::kFunk).seed);
  EXPECT_NE(make_track_spec(1, 3, Style::kFunk).seed, make_track_spec(2, 3, Style::kFunk).seed);
}

TEST(MusicSynth, KeyNames) {
  EXPECT_EQ(key_name(9, true), "A minor");
  EXPECT_EQ(key_name(6, false), "F# major");
}

// Every style puts a drum hit on each beat: the level just after a beat is well above the
// level just before it on nearly every beat.
TEST(MusicSynth, EveryStyleHitsTheBeatsAndIsDeterministic) {
  constexpr int sr = 22050;
  for (const Style style : kStyles) {
    TrackSpec spec = make_track_spec(5, 0, style);
    spec.bars = 4;
    spec.duration_s = spec.first_beat_s + spec.bars * 240.0 / spec.bpm + 1.2;
    const std::vector<float> audio = synthesize_track(spec, sr);
    ASSERT_EQ(audio.size(), static_cast<size_t>(std::llround(spec.duration_s * sr)));
    float peak = 0;
    for (const float v : audio) peak = std::max(peak, std::abs(v));
    EXPECT_NEAR(peak, 0.89f, 1e-4);
    EXPECT_LT(rms(audio, 0.0, spec.first_beat_s - 0.01, sr), 1e-6)
        << "silence before the first beat";
    int accented = 0;
    const auto beats = beat_times_s(spec);
    for (const double t : beats) {
      if (rms(audio, t, t + 0.04, sr) > 1.5 * rms(audio, t - 0.04, t, sr)) ++accented;
    }
    EXPECT_GE(accented, static_cast<int>(0.9 * beats.size())) << style_name(style);
    if (style == Style::kHouse) {
      EXPECT_EQ(audio, synthesize_track(spec, sr)) << "same spec, same samples";
    }
  }
}

}  // namespace
}  // namespace dancerl::corpus
