#pragma once
// Synthetic music with known beat times, for the music tests: clicks, and drum patterns
// (kick, snare, hi-hat) with a bass line and a sustained chord, optionally after silence.

#include <cstdint>
#include <vector>

namespace dancerl::music::testing {

struct Track {
  std::vector<float> samples;  // mono
  int sample_rate = 0;
  std::vector<double> beat_times;  // s, the true beats
};

// A 1 ms-decay click on every beat from `start_s`.
Track click_track(double bpm, double duration_s, int sample_rate, double start_s = 0.0);

struct DrumPattern {
  double bpm = 120.0;
  double duration_s = 20.0;
  double silence_s = 0.0;          // silence before the music (beats start after it)
  double kick_gain = 1.0;          // kick on beats 1 and 3 of each 4/4 bar
  double snare_gain = 0.7;         // snare on 2 and 4
  double hat_gain = 0.3;           // hi-hat on every subdivision
  int hat_subdivision = 2;         // hats per beat: 2 = eighths, 4 = sixteenths
  bool syncopated_kick = false;    // an extra kick on the "and" of beat 2
  bool four_on_the_floor = false;  // kick on every beat (snare still on 2 and 4)
  bool offbeat_hats = false;       // hats only on the "and" of each beat (house)
  double bass_gain = 0.4;          // bass note on every eighth, root changes per bar
  double chord_gain = 0.15;        // sustained triad, changes per bar
  uint32_t seed = 1;
};
Track drum_track(const DrumPattern& pattern, int sample_rate);

// A sine of `hz` with amplitude `amplitude`.
std::vector<float> tone(double hz, double duration_s, int sample_rate, double amplitude = 0.5);

// Beat-tracking figures against the truth with a tolerance in seconds: the share of true
// beats that have an estimate within tol, and the share of estimates with no true beat
// within tol.
struct BeatScore {
  double found = 0.0;     // recall
  double spurious = 0.0;  // 1 − precision
  double mean_abs_error_s = 0.0;
};
BeatScore score_beats(const std::vector<double>& estimated, const std::vector<double>& truth,
                      double tolerance_s);

}  // namespace dancerl::music::testing
