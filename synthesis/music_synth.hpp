#pragma once
// The corpus's music: a track is a 4/4 arrangement in one style, tempo and key, made of
// synthesized drums, a bass line, chords and a lead, with exactly known beat times (every
// drum pattern has its kick or snare on the beat, so the beats are audible).

#include <cstdint>
#include <string>
#include <vector>

#include "synthesis/style.hpp"

namespace dancerl::corpus {

struct TrackSpec {
  std::string id;  // "t00", "t01", ...
  Style style = Style::kHouse;
  double bpm = 120;  // constant tempo
  int key_root = 0;  // pitch class of the tonic, 0 = C .. 11 = B
  bool minor = true;
  double first_beat_s = 0.2;  // time of the first downbeat (silence before it)
  int bars = 16;              // bars of music; one more downbeat (the final hit) ends it
  double duration_s = 32;     // first_beat_s + 4 * bars beats + the tail of the last hit
  uint64_t seed = 0;          // this track's own random stream (patterns, timbres, noise)
};

// Track `index` of a corpus: its style, tempo in the style's range, key, length in
// [20, 40] s. Depends only on (corpus_seed, index, style).
TrackSpec make_track_spec(uint64_t corpus_seed, int index, Style style);

// Times of every beat (s), the first downbeat and the final hit included.
std::vector<double> beat_times_s(const TrackSpec& spec);

// "A minor", "F# major".
std::string key_name(int key_root, bool minor);

// The mono mix, peak-normalized to 0.89, `duration_s * sample_rate` samples.
std::vector<float> synthesize_track(const TrackSpec& spec, int sample_rate);

}  // namespace dancerl::corpus
