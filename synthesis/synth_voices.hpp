#pragma once
// The instruments of the corpus's music: synthesized drums and pitched voices, each added
// into a mono buffer at a given start time. Everything is computed in double from the
// arguments and the corpus's own Rng (noise), so the same calls give the same samples.

#include <cmath>
#include <vector>

#include "synthesis/rng.hpp"

namespace dancerl::corpus {

struct AudioBuffer {
  std::vector<double> samples;  // (frames) mono
  int sample_rate = 22050;      // Hz
};

// Drums. `gain` is the peak amplitude before mixing; times in seconds.
void add_kick(AudioBuffer& out, double t0, double gain, double start_hz, double end_hz,
              double decay_s);
void add_snare(AudioBuffer& out, double t0, double gain, double tone_hz, double decay_s,
               Rng& noise);
void add_clap(AudioBuffer& out, double t0, double gain, Rng& noise);
void add_hat(AudioBuffer& out, double t0, double gain, double decay_s, Rng& noise);
void add_rim(AudioBuffer& out, double t0, double gain);
void add_shaker(AudioBuffer& out, double t0, double gain, Rng& noise);

// Pitched voices, each with its own envelope and spectrum.
enum class Timbre {
  kSineBass,    // sine + 2nd harmonic, short decay (hip-hop, latin sub)
  kSawBass,     // filtered saw with a filter envelope (house, funk)
  kReeseBass,   // two detuned saws, low-passed (breakbeat)
  kFmPiano,     // two-operator FM electric piano (hip-hop)
  kPluck,       // Karplus-Strong plucked string (house, latin)
  kPad,         // three detuned saws, slow attack (breakbeat, house)
  kOrgan,       // additive drawbar organ (funk)
  kClav,        // bright short pulse (funk "chicken scratch")
  kBrass,       // saw with a swelling filter (funk lead)
  kMarimba,     // sine with its 4th partial, fast decay (latin)
  kSquareLead,  // pulse lead with vibrato (breakbeat, house)
};

// Adds a note of MIDI pitch `midi` lasting `duration_s` (plus the voice's release).
void add_note(AudioBuffer& out, Timbre timbre, double t0, double duration_s, double midi,
              double gain, Rng& noise);

inline double midi_to_hz(double midi) {
  return 440.0 * std::exp2((midi - 69.0) / 12.0);
}

}  // namespace dancerl::corpus
