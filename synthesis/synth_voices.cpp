#include "synthesis/synth_voices.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dancerl::corpus {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Sample range [first, last) covering t0 .. t0 + length_s, clipped to the buffer.
struct Span {
  size_t first = 0;
  size_t last = 0;
};
Span span_of(const AudioBuffer& out, double t0, double length_s) {
  const double sr = out.sample_rate;
  const auto n = static_cast<double>(out.samples.size());
  const double a = std::clamp(std::ceil(t0 * sr), 0.0, n);
  const double b = std::clamp(std::ceil((t0 + length_s) * sr), 0.0, n);
  return {static_cast<size_t>(a), static_cast<size_t>(b)};
}

// Seconds since the event start at sample i.
double time_at(const AudioBuffer& out, size_t i, double t0) {
  return static_cast<double>(i) / out.sample_rate - t0;
}

// PolyBLEP correction of a naive saw/pulse step (Valimaki & Huovilainen 2007): t is the
// phase in [0, 1), dt the phase increment per sample.
double poly_blep(double t, double dt) {
  if (t < dt) {
    t /= dt;
    return t + t - t * t - 1.0;
  }
  if (t > 1.0 - dt) {
    t = (t - 1.0) / dt;
    return t * t + t + t + 1.0;
  }
  return 0.0;
}

struct Oscillator {
  double phase = 0;  // [0, 1)
  double step(double hz, double sr) {
    const double p = phase;
    phase += hz / sr;
    phase -= std::floor(phase);
    return p;
  }
};

double saw(double phase, double dt) {
  return 2.0 * phase - 1.0 - poly_blep(phase, dt);
}
double pulse(double phase, double dt, double width) {
  double v = phase < width ? 1.0 : -1.0;
  v += poly_blep(phase, dt);
  double shifted = phase + (1.0 - width);
  shifted -= std::floor(shifted);
  v -= poly_blep(shifted, dt);
  return v;
}

// Topology-preserving-transform state-variable filter (Zavalishin, "The Art of VA Filter
// Design", 2012, ch. 4): low-pass, band-pass and high-pass outputs from one state.
class StateVariableFilter {
 public:
  void set(double cutoff_hz, double q, double sr) {
    const double fc = std::clamp(cutoff_hz, 20.0, 0.45 * sr);
    const double g = std::tan(std::numbers::pi * fc / sr);
    k_ = 1.0 / q;
    a1_ = 1.0 / (1.0 + g * (g + k_));
    a2_ = g * a1_;
    a3_ = g * a2_;
  }
  // Returns low-pass; band() and high() give the other outputs of the same sample.
  double process(double v0) {
    const double v3 = v0 - ic2_;
    const double v1 = a1_ * ic1_ + a2_ * v3;
    const double v2 = ic2_ + a2_ * ic1_ + a3_ * v3;
    ic1_ = 2.0 * v1 - ic1_;
    ic2_ = 2.0 * v2 - ic2_;
    band_ = v1;
    high_ = v0 - k_ * v1 - v2;
    return v2;
  }
  double band() const { return band_; }
  double high() const { return high_; }

 private:
  double k_ = 1, a1_ = 0, a2_ = 0, a3_ = 0, ic1_ = 0, ic2_ = 0, band_ = 0, high_ = 0;
};

// Attack (linear) - exponential decay to sustain - exponential release after note-off.
struct Envelope {
  double attack_s;
  double decay_s;
  double sustain;
  double release_s;
  double at(double t, double duration_s) const {
    if (t < 0) return 0;
    double v = t < attack_s ? t / attack_s
                            : sustain + (1.0 - sustain) * std::exp(-(t - attack_s) / decay_s);
    if (t > duration_s) v *= std::exp(-(t - duration_s) / release_s);
    return v;
  }
  double length(double duration_s) const { return duration_s + 6.0 * release_s; }
};

double white(Rng& noise) {
  return 2.0 * noise.uniform() - 1.0;
}

}  // namespace

void add_kick(AudioBuffer& out, double t0, double gain, double start_hz, double end_hz,
              double decay_s) {
  const Span s = span_of(out, t0, 6.0 * decay_s);
  const double sr = out.sample_rate;
  double phase = 0;
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    const double hz = end_hz + (start_hz - end_hz) * std::exp(-t / 0.035);
    phase += hz / sr;
    const double body = std::sin(kTwoPi * phase) * std::exp(-t / decay_s);
    const double click = t < 0.004 ? (1.0 - t / 0.004) * 0.4 : 0.0;
    out.samples[i] += gain * std::tanh(1.5 * (body + click));
  }
}

void add_snare(AudioBuffer& out, double t0, double gain, double tone_hz, double decay_s,
               Rng& noise) {
  const Span s = span_of(out, t0, 6.0 * decay_s);
  StateVariableFilter hp;
  hp.set(1800.0, 0.8, out.sample_rate);
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    hp.process(white(noise));
    const double rattle = hp.high() * std::exp(-t / decay_s);
    const double tone = std::sin(kTwoPi * tone_hz * t) * std::exp(-t / (0.4 * decay_s));
    out.samples[i] += gain * (0.75 * rattle + 0.5 * tone);
  }
}

void add_clap(AudioBuffer& out, double t0, double gain, Rng& noise) {
  // Three quick bursts then a tail: the hands of a few people, band-passed at about 1.2 kHz.
  const Span s = span_of(out, t0, 0.4);
  StateVariableFilter bp;
  bp.set(1200.0, 1.5, out.sample_rate);
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    bp.process(white(noise));
    double env = std::exp(-t / 0.09);
    for (const double burst : {0.0, 0.011, 0.022})
      if (t >= burst && t < burst + 0.011) env += std::exp(-(t - burst) / 0.003);
    out.samples[i] += gain * 1.6 * bp.band() * env;
  }
}

void add_hat(AudioBuffer& out, double t0, double gain, double decay_s, Rng& noise) {
  const Span s = span_of(out, t0, 6.0 * decay_s);
  StateVariableFilter hp;
  hp.set(7000.0, 0.7, out.sample_rate);
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    hp.process(white(noise));
    out.samples[i] += gain * hp.high() * std::exp(-t / decay_s);
  }
}

void add_rim(AudioBuffer& out, double t0, double gain) {
  const Span s = span_of(out, t0, 0.06);
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    const double v = std::sin(kTwoPi * 1700.0 * t) + 0.6 * std::sin(kTwoPi * 820.0 * t);
    out.samples[i] += gain * v * std::exp(-t / 0.012);
  }
}

void add_shaker(AudioBuffer& out, double t0, double gain, Rng& noise) {
  const Span s = span_of(out, t0, 0.09);
  StateVariableFilter bp;
  bp.set(5500.0, 1.0, out.sample_rate);
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    bp.process(white(noise));
    const double env = (t < 0.012 ? t / 0.012 : std::exp(-(t - 0.012) / 0.02));
    out.samples[i] += gain * bp.band() * env;
  }
}

void add_note(AudioBuffer& out, Timbre timbre, double t0, double duration_s, double midi,
              double gain, Rng& noise) {
  const double sr = out.sample_rate;
  const double hz = midi_to_hz(midi);
  const double dt = hz / sr;
  Envelope env{0.005, 0.3, 0.6, 0.08};
  switch (timbre) {
    case Timbre::kSineBass:
      env = {0.004, 0.25, 0.5, 0.05};
      break;
    case Timbre::kSawBass:
      env = {0.003, 0.12, 0.55, 0.04};
      break;
    case Timbre::kReeseBass:
      env = {0.01, 0.5, 0.8, 0.08};
      break;
    case Timbre::kFmPiano:
      env = {0.002, 0.6, 0.25, 0.15};
      break;
    case Timbre::kPluck:
      env = {0.001, 10.0, 1.0, 0.1};
      break;
    case Timbre::kPad:
      env = {0.25, 1.0, 0.8, 0.35};
      break;
    case Timbre::kOrgan:
      env = {0.01, 0.2, 0.9, 0.06};
      break;
    case Timbre::kClav:
      env = {0.001, 0.06, 0.0, 0.02};
      break;
    case Timbre::kBrass:
      env = {0.04, 0.25, 0.7, 0.08};
      break;
    case Timbre::kMarimba:
      env = {0.001, 0.25, 0.0, 0.1};
      break;
    case Timbre::kSquareLead:
      env = {0.01, 0.3, 0.6, 0.1};
      break;
  }
  const Span s = span_of(out, t0, env.length(duration_s));
  Oscillator a, b, c;
  StateVariableFilter filter;
  // Karplus-Strong delay line: one period of noise, averaged as it recirculates.
  std::vector<double> string;
  size_t string_pos = 0;
  if (timbre == Timbre::kPluck) {
    string.resize(std::max<size_t>(2, static_cast<size_t>(std::lround(sr / hz))));
    for (double& v : string) v = white(noise);
  }
  for (size_t i = s.first; i < s.last; ++i) {
    const double t = time_at(out, i, t0);
    const double e = env.at(t, duration_s);
    double v = 0;
    switch (timbre) {
      case Timbre::kSineBass: {
        const double p = a.step(hz, sr);
        v = std::sin(kTwoPi * p) + 0.25 * std::sin(2.0 * kTwoPi * p);
        break;
      }
      case Timbre::kSawBass: {
        filter.set(180.0 + 1800.0 * std::exp(-t / 0.07), 2.0, sr);
        v = 0.8 * filter.process(saw(a.step(hz, sr), dt));
        break;
      }
      case Timbre::kReeseBass: {
        filter.set(420.0 + 200.0 * std::sin(kTwoPi * 0.5 * t), 1.2, sr);
        const double raw = saw(a.step(hz * 0.995, sr), dt) + saw(b.step(hz * 1.005, sr), dt);
        v = 0.6 * filter.process(raw);
        break;
      }
      case Timbre::kFmPiano: {
        const double index = 1.6 * std::exp(-t / 0.35);
        const double mod = std::sin(kTwoPi * b.step(hz, sr));
        v = std::sin(kTwoPi * a.step(hz, sr) + index * mod);
        break;
      }
      case Timbre::kPluck: {
        const size_t next = (string_pos + 1) % string.size();
        const double y = 0.996 * 0.5 * (string[string_pos] + string[next]);
        v = string[string_pos];
        string[string_pos] = y;
        string_pos = next;
        break;
      }
      case Timbre::kPad: {
        filter.set(1400.0, 0.7, sr);
        const double raw = saw(a.step(hz * 0.993, sr), dt) + saw(b.step(hz, sr), dt) +
                           saw(c.step(hz * 1.007, sr), dt);
        v = 0.4 * filter.process(raw);
        break;
      }
      case Timbre::kOrgan: {
        const double p = a.step(hz, sr);
        v = 0.6 * std::sin(kTwoPi * p) + 0.3 * std::sin(2 * kTwoPi * p) +
            0.2 * std::sin(3 * kTwoPi * p) + 0.1 * std::sin(4 * kTwoPi * p);
        break;
      }
      case Timbre::kClav: {
        filter.set(2500.0, 1.0, sr);
        v = filter.process(pulse(a.step(hz, sr), dt, 0.25));
        break;
      }
      case Timbre::kBrass: {
        filter.set(500.0 + 2500.0 * std::min(1.0, t / 0.08) * std::exp(-t / 0.6), 1.0, sr);
        v = 0.7 * filter.process(saw(a.step(hz, sr), dt));
        break;
      }
      case Timbre::kMarimba: {
        const double p = a.step(hz, sr);
        v = std::sin(kTwoPi * p) + 0.3 * std::sin(4.0 * kTwoPi * p) * std::exp(-t / 0.03);
        break;
      }
      case Timbre::kSquareLead: {
        const double vibrato = 1.0 + 0.004 * std::sin(kTwoPi * 5.5 * t) * std::min(1.0, t / 0.3);
        filter.set(3000.0, 0.8, sr);
        v = 0.5 * filter.process(pulse(a.step(hz * vibrato, sr), dt, 0.4));
        break;
      }
    }
    out.samples[i] += gain * e * v;
  }
}

}  // namespace dancerl::corpus
