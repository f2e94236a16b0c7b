// On every track of the default corpus (seed 1, 20 tracks, the
// styles in turn), the beat tracker finds ≥ 95% of the true beats within ±2 frames (67 ms)
// with ≤ 5% spurious beats. Tracks go the way the corpus stores them: 16-bit WAV at the
// corpus rate, read back through load_music_features. Built only when storage/ provides
// dancerl_corpus; takes a few seconds (synthesis and resampling of ~10 min of audio).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "core/music/audio.hpp"
#include "core/music/features.hpp"
#include "synthesis/corpus.hpp"
#include "synthesis/music_synth.hpp"
#include "tests/music/synth.hpp"

namespace dancerl::music {
namespace {

TEST(CorpusBeats, EveryDefaultCorpusTrack) {
  const corpus::CorpusConfig config;  // the defaults: the corpus `dancerl corpus make` makes
  const auto wav = std::filesystem::temp_directory_path() /
                   ("dancerl_corpus_beats_" + std::to_string(::getpid()) + ".wav");
  double worst_found = 1.0, worst_spurious = 0.0;
  for (int t = 0; t < config.tracks; ++t) {
    const auto style = corpus::kStyles[static_cast<size_t>(t % corpus::kNumStyles)];
    const auto spec = corpus::make_track_spec(config.seed, t, style);
    ASSERT_TRUE(write_wav(wav.string(), corpus::synthesize_track(spec, config.sample_rate),
                          config.sample_rate));
    const auto f = load_music_features(wav.string());
    ASSERT_TRUE(f) << f.error().message;
    const auto s = testing::score_beats(f->beat_times_s, corpus::beat_times_s(spec), 2.0 / kFps);
    std::printf(
        "  %s %-9s %5.1f BPM -> %6.2f  found %5.1f%%  spurious %4.1f%%  mean |err| %4.1f ms\n",
        spec.id.c_str(), std::string(corpus::style_name(style)).c_str(), spec.bpm, f->tempo_bpm,
        100 * s.found, 100 * s.spurious, 1000 * s.mean_abs_error_s);
    EXPECT_GE(s.found, 0.95) << spec.id;
    EXPECT_LE(s.spurious, 0.05) << spec.id;
    worst_found = std::min(worst_found, s.found);
    worst_spurious = std::max(worst_spurious, s.spurious);
  }
  std::filesystem::remove(wav);
  std::printf("  %d tracks: worst found %.1f%%, worst spurious %.1f%%\n", config.tracks,
              100 * worst_found, 100 * worst_spurious);
}

}  // namespace
}  // namespace dancerl::music
