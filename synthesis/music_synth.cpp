#include "synthesis/music_synth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "synthesis/rng.hpp"
#include "synthesis/synth_voices.hpp"

namespace dancerl::corpus {
namespace {

constexpr int kStepsPerBar = 16;  // sixteenth notes
constexpr double kTailS = 1.2;    // after the final hit
constexpr double kMinDurationS = 20.0;
constexpr double kMaxDurationS = 40.0;
constexpr std::array<int, 7> kMajorScale = {0, 2, 4, 5, 7, 9, 11};
constexpr std::array<int, 7> kMinorScale = {0, 2, 3, 5, 7, 8, 10};

using Steps = std::array<double, kStepsPerBar>;  // velocity per sixteenth, 0 = silent

Steps hits(std::initializer_list<int> steps, double velocity = 1.0) {
  Steps s{};
  for (const int i : steps) s[static_cast<size_t>(i)] = velocity;
  return s;
}
Steps every(int period, int offset, double velocity = 1.0) {
  Steps s{};
  for (int i = offset; i < kStepsPerBar; i += period) s[static_cast<size_t>(i)] = velocity;
  return s;
}
Steps plus(Steps a, const Steps& b) {
  for (size_t i = 0; i < a.size(); ++i) a[i] = std::max(a[i], b[i]);
  return a;
}

struct DrumPattern {
  Steps kick{}, snare{}, clap{}, hat{}, open_hat{}, rim{}, shaker{};
};

struct BassNote {
  int step;
  double length_steps;
  int semitones;  // above the chord root
};

struct StyleSound {
  DrumPattern drums;
  double swing = 0.5;  // position of the second sixteenth of each pair, in eighths
  double kick_start_hz = 150, kick_end_hz = 50, kick_decay_s = 0.18;
  double snare_tone_hz = 190, snare_decay_s = 0.12;
  std::vector<BassNote> bass;
  Timbre bass_timbre = Timbre::kSineBass;
  Timbre chord_timbre = Timbre::kPad;
  Timbre lead_timbre = Timbre::kPluck;
  std::vector<std::pair<int, double>> chord_hits;  // (step, length in steps)
  bool arpeggio = false;  // chord tones one after another instead of together
  bool sevenths = false;
  int bars_per_chord = 1;
  std::vector<int> progression;  // scale degrees (0-based)
};

template <class T>
T pick(Rng& rng, std::initializer_list<T> options) {
  const int i = rng.uniform_int(0, static_cast<int>(options.size()) - 1);
  return *(options.begin() + i);
}

StyleSound sound_of(Style style, bool minor, Rng& rng) {
  StyleSound s;
  const auto progression = [&](std::initializer_list<std::vector<int>> minor_options,
                               std::initializer_list<std::vector<int>> major_options) {
    return minor ? pick(rng, minor_options) : pick(rng, major_options);
  };
  switch (style) {
    case Style::kHouse: {  // four-on-the-floor, clap on 2 and 4, open hat on the off-beats
      s.drums.kick = every(4, 0);
      s.drums.clap = hits({4, 12});
      s.drums.open_hat = every(4, 2, 0.8);
      s.drums.hat = rng.chance(0.5) ? every(2, 0, 0.5) : every(1, 0, 0.35);
      s.kick_start_hz = rng.uniform(140, 170);
      s.kick_end_hz = rng.uniform(45, 55);
      s.bass = {{2, 1.6, 0}, {6, 1.6, 0}, {10, 1.6, 0}, {14, 1.6, rng.chance(0.5) ? 12 : 7}};
      s.bass_timbre = pick(rng, {Timbre::kSawBass, Timbre::kSineBass});
      s.chord_timbre = pick(rng, {Timbre::kOrgan, Timbre::kPad, Timbre::kClav});
      s.chord_hits = s.chord_timbre == Timbre::kPad
                         ? std::vector<std::pair<int, double>>{{0, 15}}
                         : std::vector<std::pair<int, double>>{{3, 1.5}, {6, 1.5}, {10, 2}};
      s.lead_timbre = pick(rng, {Timbre::kPluck, Timbre::kSquareLead});
      s.progression = progression({{0, 5, 2, 6}, {0, 3, 5, 4}, {0, 6, 5, 6}},
                                  {{0, 4, 5, 3}, {0, 3, 4, 3}, {5, 3, 0, 4}});
      break;
    }
    case Style::kHipHop: {  // boom-bap: kick 1 and 3 (+ pickups), snare 2 and 4, swung hats
      s.drums.kick = pick(rng, {hits({0, 7, 8}), hits({0, 8, 10}), hits({0, 3, 8, 11})});
      s.drums.snare = hits({4, 12});
      s.drums.hat = every(2, 0, 0.55);
      s.drums.hat[2] = s.drums.hat[6] = 0.35;
      s.swing = rng.uniform(0.56, 0.62);
      s.kick_start_hz = rng.uniform(110, 130);
      s.kick_end_hz = rng.uniform(42, 50);
      s.kick_decay_s = 0.28;
      s.snare_tone_hz = rng.uniform(170, 210);
      s.snare_decay_s = 0.16;
      s.bass = {{0, 5, 0}, {7, 1.5, 0}, {10, 4, rng.chance(0.5) ? 7 : 0}};
      s.bass_timbre = Timbre::kSineBass;
      s.chord_timbre = pick(rng, {Timbre::kFmPiano, Timbre::kPad});
      s.chord_hits = {{0, 7}, {8, 7}};
      s.sevenths = true;
      s.bars_per_chord = 2;
      s.lead_timbre = pick(rng, {Timbre::kFmPiano, Timbre::kMarimba});
      s.progression = progression({{0, 3}, {0, 5, 3, 4}, {1, 4}}, {{1, 4, 0, 0}, {0, 5, 1, 4}});
      break;
    }
    case Style::kFunk: {  // kick 1 and 3 with syncopation, snare 2 and 4 with ghost notes
      s.drums.kick = pick(rng, {hits({0, 6, 8}), hits({0, 3, 8, 10}), hits({0, 8, 11})});
      s.drums.snare = plus(hits({4, 12}), hits({7, 15}, 0.25));
      s.drums.hat = every(1, 0, 0.3);
      for (int i = 0; i < kStepsPerBar; i += 2) s.drums.hat[static_cast<size_t>(i)] = 0.6;
      s.swing = rng.uniform(0.5, 0.54);
      s.snare_tone_hz = rng.uniform(200, 240);
      s.bass = {{0, 1.5, 0},  {3, 0.8, 12},  {6, 1.5, 0},  {8, 1.5, 0},
                {10, 0.8, 7}, {11, 0.8, 12}, {14, 1.5, 10}};
      s.bass_timbre = Timbre::kSawBass;
      s.chord_timbre = pick(rng, {Timbre::kClav, Timbre::kOrgan});
      s.chord_hits = {{1, 0.7}, {3, 0.7}, {6, 0.7}, {9, 0.7}, {11, 0.7}, {14, 0.7}};
      s.sevenths = true;
      s.lead_timbre = pick(rng, {Timbre::kBrass, Timbre::kSquareLead});
      s.progression =
          progression({{0, 3}, {0, 0, 3, 3}, {0, 6, 5, 6}}, {{0, 3}, {1, 4}, {0, 3, 4, 3}});
      break;
    }
    case Style::kBreakbeat: {  // kick 1 and 3 with a broken pickup, snare 2 and 4, fast hats
      s.drums.kick = pick(rng, {hits({0, 8, 10}), hits({0, 2, 8, 11}), hits({0, 8, 9})});
      s.drums.snare = plus(hits({4, 12}), hits({7, 14}, 0.3));
      s.drums.hat = every(2, 0, 0.5);
      s.drums.open_hat = hits({6}, 0.5);
      s.kick_start_hz = rng.uniform(160, 190);
      s.kick_end_hz = rng.uniform(50, 60);
      s.kick_decay_s = 0.14;
      s.snare_tone_hz = rng.uniform(220, 260);
      s.snare_decay_s = 0.1;
      s.bass = {{0, 6, 0}, {6, 3.5, 0}, {10, 6, rng.chance(0.5) ? 3 : 5}};
      s.bass_timbre = pick(rng, {Timbre::kReeseBass, Timbre::kSawBass});
      s.chord_timbre = Timbre::kPad;
      s.chord_hits = {{0, 15}};
      s.lead_timbre = pick(rng, {Timbre::kSquareLead, Timbre::kPluck});
      s.progression = progression({{0, 5, 6, 0}, {0, 2, 5, 6}}, {{5, 3, 0, 4}, {0, 4, 5, 3}});
      break;
    }
    case Style::kLatin: {  // reggaeton dembow: kick on every beat, snare on 3 and 6 of 8
      s.drums.kick = every(4, 0);
      s.drums.snare = hits({3, 6, 11, 14}, 0.8);
      s.drums.rim = rng.chance(0.5) ? hits({3, 6, 11, 14}, 0.6) : Steps{};
      s.drums.shaker = every(1, 0, 0.5);
      s.drums.hat = every(4, 2, 0.4);
      s.kick_start_hz = rng.uniform(120, 150);
      s.kick_end_hz = rng.uniform(45, 52);
      s.kick_decay_s = 0.22;
      s.snare_tone_hz = rng.uniform(250, 300);
      s.snare_decay_s = 0.08;
      s.bass = {{0, 3, 0}, {4, 3, 0}, {8, 3, 0}, {12, 3, rng.chance(0.5) ? 7 : 0}};
      s.bass_timbre = Timbre::kSineBass;
      s.chord_timbre = pick(rng, {Timbre::kMarimba, Timbre::kPluck});
      s.chord_hits = {{0, 2}, {2, 2}, {4, 2}, {6, 2}, {8, 2}, {10, 2}, {12, 2}, {14, 2}};
      s.arpeggio = true;
      s.lead_timbre = pick(rng, {Timbre::kOrgan, Timbre::kBrass, Timbre::kSquareLead});
      s.progression = progression({{0, 5, 2, 6}, {0, 3, 6, 2}}, {{0, 4, 5, 3}, {5, 3, 0, 4}});
      break;
    }
  }
  return s;
}

// MIDI pitch of scale degree `degree` (may exceed 7: next octaves) above `tonic_midi`.
int scale_note(int tonic_midi, bool minor, int degree) {
  const auto& scale = minor ? kMinorScale : kMajorScale;
  const int octave = degree >= 0 ? degree / 7 : (degree - 6) / 7;
  const int d = degree - 7 * octave;
  return tonic_midi + 12 * octave + scale[static_cast<size_t>(d)];
}

// A melodic motif of two bars: onsets on the sixteenth grid, pitches as chord-tone indices
// (0 = root, 1 = third, 2 = fifth, 3 = octave...), realized against the current chord.
struct MotifNote {
  int step;  // 0 .. 31
  double length_steps;
  int chord_tone;
};
std::vector<MotifNote> make_motif(Rng& rng, double density) {
  std::vector<MotifNote> motif;
  for (int step = 0; step < 2 * kStepsPerBar; step += 2) {
    const bool strong = step % 8 == 0;
    if (!rng.chance(strong ? density + 0.3 : density)) continue;
    const int syncopate = rng.chance(0.2) ? 1 : 0;
    motif.push_back({step + syncopate, 1.0, rng.uniform_int(0, 4)});
  }
  if (motif.empty()) motif.push_back({0, 2.0, 0});
  for (size_t i = 0; i < motif.size(); ++i) {
    const int next = i + 1 < motif.size() ? motif[i + 1].step : 2 * kStepsPerBar;
    motif[i].length_steps = std::min(4.0, static_cast<double>(next - motif[i].step)) * 0.9;
  }
  return motif;
}

struct Section {
  bool bass, chords, lead, open_hats, fill;
};

}  // namespace

TrackSpec make_track_spec(uint64_t corpus_seed, int index, Style style) {
  Rng rng = Rng::derive(corpus_seed, "track", static_cast<uint64_t>(index));
  TrackSpec spec;
  char id[16];  // (snprintf: string concatenation trips a g++ 12 -Wrestrict false positive)
  std::snprintf(id, sizeof id, "t%02d", index);
  spec.id = id;
  spec.style = style;
  const TempoRange range = tempo_range(style);
  // Whole-number tempi as most dance music has them.
  spec.bpm = rng.uniform_int(static_cast<int>(range.min_bpm), static_cast<int>(range.max_bpm));
  spec.key_root = rng.uniform_int(0, 11);
  spec.minor = rng.chance(style == Style::kFunk ? 0.5 : 0.7);
  spec.first_beat_s = 0.01 * rng.uniform_int(10, 40);
  const double bar_s = 4.0 * 60.0 / spec.bpm;
  const double target_s = rng.uniform(22.0, 38.0);
  int bars = static_cast<int>(std::lround((target_s - spec.first_beat_s - kTailS) / bar_s));
  const auto duration_of = [&](int n) { return spec.first_beat_s + n * bar_s + kTailS; };
  while (duration_of(bars) > kMaxDurationS) --bars;
  while (duration_of(bars) < kMinDurationS) ++bars;
  spec.bars = bars;
  spec.duration_s = duration_of(bars);
  spec.seed = rng.next();
  return spec;
}

std::vector<double> beat_times_s(const TrackSpec& spec) {
  std::vector<double> beats;
  const double beat_s = 60.0 / spec.bpm;
  for (int k = 0; k <= 4 * spec.bars; ++k) beats.push_back(spec.first_beat_s + k * beat_s);
  return beats;
}

std::string key_name(int key_root, bool minor) {
  static constexpr std::array<const char*, 12> names = {"C",  "C#", "D",  "D#", "E",  "F",
                                                        "F#", "G",  "G#", "A",  "A#", "B"};
  return std::string(names[static_cast<size_t>(((key_root % 12) + 12) % 12)]) +
         (minor ? " minor" : " major");
}

std::vector<float> synthesize_track(const TrackSpec& spec, int sample_rate) {
  Rng rng(spec.seed);
  Rng noise = Rng::derive(spec.seed, "noise");
  const StyleSound sound = sound_of(spec.style, spec.minor, rng);

  AudioBuffer out;
  out.sample_rate = sample_rate;
  out.samples.assign(static_cast<size_t>(std::llround(spec.duration_s * sample_rate)), 0.0);

  const double beat_s = 60.0 / spec.bpm;
  const double step_s = beat_s / 4.0;
  // Time of sixteenth `step` of bar `bar`, with swing on the second sixteenth of each pair.
  const auto time_of = [&](int bar, double step) {
    const double pair = std::floor(step / 2.0);
    const double within = step - 2.0 * pair;  // [0, 2)
    const double swung = within < 1.0
                             ? within * 2.0 * sound.swing
                             : 2.0 * sound.swing + (within - 1.0) * 2.0 * (1 - sound.swing);
    return spec.first_beat_s + (bar * kStepsPerBar + 2.0 * pair + swung) * step_s;
  };

  const int tonic = spec.key_root;
  const int bass_tonic = 36 + tonic - (tonic > 6 ? 12 : 0);   // around C2
  const int chord_tonic = 60 + tonic - (tonic > 5 ? 12 : 0);  // around C4
  const int lead_tonic = chord_tonic + 12;
  const std::vector<MotifNote> motif_a = make_motif(rng, rng.uniform(0.25, 0.45));
  const std::vector<MotifNote> motif_b = make_motif(rng, rng.uniform(0.25, 0.45));

  // Sections of four bars: drums always (they carry the beat), the other parts enter and
  // leave; one section in the middle is a breakdown without the lead.
  const int sections = (spec.bars + 3) / 4;
  const int breakdown = sections > 3 ? rng.uniform_int(2, sections - 1) : -1;
  std::vector<Section> plan;
  for (int k = 0; k < sections; ++k) {
    plan.push_back({k > 0 || rng.chance(0.5), k > 0, k >= 2 && k != breakdown, rng.chance(0.6),
                    k + 1 < sections && rng.chance(0.7)});
  }

  const double hat_decay = spec.style == Style::kHouse ? 0.03 : 0.04;
  for (int bar = 0; bar < spec.bars; ++bar) {
    const Section& section = plan[static_cast<size_t>(bar / 4)];
    const bool fill_bar = section.fill && bar % 4 == 3;
    const DrumPattern& d = sound.drums;
    for (int step = 0; step < kStepsPerBar; ++step) {
      const size_t i = static_cast<size_t>(step);
      const double t = time_of(bar, step);
      if (d.kick[i] > 0)
        add_kick(out, t, 0.9 * d.kick[i], sound.kick_start_hz, sound.kick_end_hz,
                 sound.kick_decay_s);
      double snare = d.snare[i];
      if (fill_bar && step >= 12) snare = std::max(snare, step % 2 == 0 ? 0.6 : 0.35);
      if (snare > 0)
        add_snare(out, t, 0.55 * snare, sound.snare_tone_hz, sound.snare_decay_s, noise);
      if (d.clap[i] > 0) add_clap(out, t, 0.5 * d.clap[i], noise);
      if (d.hat[i] > 0) add_hat(out, t, 0.16 * d.hat[i], hat_decay, noise);
      if (d.open_hat[i] > 0 && section.open_hats)
        add_hat(out, t, 0.12 * d.open_hat[i], 0.12, noise);
      if (d.rim[i] > 0) add_rim(out, t, 0.25 * d.rim[i]);
      if (d.shaker[i] > 0) add_shaker(out, t, 0.08 * d.shaker[i], noise);
    }

    const int chord_index =
        (bar / sound.bars_per_chord) % static_cast<int>(sound.progression.size());
    const int degree = sound.progression[static_cast<size_t>(chord_index)];
    const int bass_root = scale_note(bass_tonic, spec.minor, degree);
    if (section.bass) {
      for (const BassNote& n : sound.bass) {
        add_note(out, sound.bass_timbre, time_of(bar, n.step), n.length_steps * step_s,
                 bass_root + n.semitones, 0.35, noise);
      }
    }
    const int tones = sound.sevenths ? 4 : 3;
    if (section.chords) {
      int arp = 0;
      for (const auto& [step, length] : sound.chord_hits) {
        for (int k = 0; k < tones; ++k) {
          if (sound.arpeggio && k != arp % tones) continue;
          const int midi = scale_note(chord_tonic, spec.minor, degree + 2 * k);
          add_note(out, sound.chord_timbre, time_of(bar, step), length * step_s, midi,
                   sound.arpeggio ? 0.16 : 0.09, noise);
        }
        ++arp;
      }
    }
    if (section.lead) {
      const auto& motif = (bar / 4) % 2 == 0 ? motif_a : motif_b;
      for (const MotifNote& n : motif) {
        if (n.step / kStepsPerBar != bar % 2) continue;
        const int midi = scale_note(lead_tonic, spec.minor, degree + 2 * n.chord_tone);
        add_note(out, sound.lead_timbre, time_of(bar, n.step % kStepsPerBar),
                 n.length_steps * step_s, midi, 0.14, noise);
      }
    }
  }
  // The final hit on the downbeat after the last bar: kick, a long cymbal, the tonic chord.
  const double end_t = time_of(spec.bars, 0);
  add_kick(out, end_t, 0.9, sound.kick_start_hz, sound.kick_end_hz, sound.kick_decay_s);
  add_hat(out, end_t, 0.15, 0.5, noise);
  add_note(out, sound.bass_timbre, end_t, 0.8, bass_tonic, 0.35, noise);
  for (int k = 0; k < 3; ++k)
    add_note(out, Timbre::kPad, end_t, 0.7, scale_note(chord_tonic, spec.minor, 2 * k), 0.09,
             noise);

  double peak = 1e-9;
  for (const double v : out.samples) peak = std::max(peak, std::abs(v));
  std::vector<float> mix(out.samples.size());
  // Fade the last 50 ms so the file ends in silence.
  const size_t fade = static_cast<size_t>(0.05 * sample_rate);
  for (size_t i = 0; i < mix.size(); ++i) {
    double g = 0.89 / peak;
    if (i + fade > mix.size()) g *= static_cast<double>(mix.size() - i) / static_cast<double>(fade);
    mix[i] = static_cast<float>(out.samples[i] * g);
  }
  return mix;
}

}  // namespace dancerl::corpus
