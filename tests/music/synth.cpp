#include "tests/music/synth.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace dancerl::music::testing {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

void add_kick(std::vector<float>& y, int sr, double at_s, double gain) {
  // Sine swept from 150 Hz to 50 Hz in ~30 ms, 150 ms decay.
  const long start = std::lround(at_s * sr);
  double phase = 0.0;
  for (long i = 0; i < static_cast<long>(0.4 * sr) && start + i < static_cast<long>(y.size());
       ++i) {
    const double t = static_cast<double>(i) / sr;
    phase += kTwoPi * (50.0 + 100.0 * std::exp(-t / 0.03)) / sr;
    y[start + i] += static_cast<float>(gain * std::exp(-t / 0.15) * std::sin(phase));
  }
}

void add_noise_hit(std::vector<float>& y, int sr, double at_s, double gain, double decay_s,
                   bool high_pass, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const long start = std::lround(at_s * sr);
  double previous = 0.0;
  for (long i = 0;
       i < static_cast<long>(6 * decay_s * sr) && start + i < static_cast<long>(y.size()); ++i) {
    const double t = static_cast<double>(i) / sr;
    const double noise = u(rng);
    const double x = high_pass ? 0.5 * (noise - previous) : noise;
    previous = noise;
    y[start + i] += static_cast<float>(gain * std::exp(-t / decay_s) * x);
  }
}

void add_snare(std::vector<float>& y, int sr, double at_s, double gain, std::mt19937& rng) {
  add_noise_hit(y, sr, at_s, 0.7 * gain, 0.06, false, rng);
  const long start = std::lround(at_s * sr);
  for (long i = 0; i < static_cast<long>(0.3 * sr) && start + i < static_cast<long>(y.size());
       ++i) {
    const double t = static_cast<double>(i) / sr;
    y[start + i] +=
        static_cast<float>(0.5 * gain * std::exp(-t / 0.05) * std::sin(kTwoPi * 185.0 * t));
  }
}

// A note of `hz` with 5 ms attack and exponential decay, harmonics 1..3 (a soft saw).
void add_note(std::vector<float>& y, int sr, double at_s, double length_s, double hz, double gain) {
  const long start = std::lround(at_s * sr);
  const long length = std::lround(length_s * sr);
  for (long i = 0; i < length && start + i < static_cast<long>(y.size()); ++i) {
    const double t = static_cast<double>(i) / sr;
    const double env = std::min(1.0, t / 0.005) * std::exp(-t / (0.6 * length_s));
    double v = 0.0;
    for (int h = 1; h <= 3; ++h) v += std::sin(kTwoPi * hz * h * t) / h;
    y[start + i] += static_cast<float>(gain * env * v);
  }
}

}  // namespace

Track click_track(double bpm, double duration_s, int sample_rate, double start_s) {
  Track track;
  track.sample_rate = sample_rate;
  track.samples.assign(static_cast<size_t>(duration_s * sample_rate), 0.0f);
  const double period = 60.0 / bpm;
  for (double t = start_s; t < duration_s - 0.01; t += period) {
    track.beat_times.push_back(t);
    const long start = std::lround(t * sample_rate);
    for (long i = 0; i < sample_rate / 100 && start + i < static_cast<long>(track.samples.size());
         ++i) {
      const double s = static_cast<double>(i) / sample_rate;
      track.samples[start + i] +=
          static_cast<float>(0.8 * std::exp(-s / 0.001) * std::sin(kTwoPi * 1500.0 * s));
    }
  }
  return track;
}

Track drum_track(const DrumPattern& p, int sample_rate) {
  Track track;
  track.sample_rate = sample_rate;
  const double total_s = p.silence_s + p.duration_s;
  track.samples.assign(static_cast<size_t>(total_s * sample_rate), 0.0f);
  auto& y = track.samples;
  std::mt19937 rng(p.seed);
  const double beat = 60.0 / p.bpm;
  // Roots of a i–VI–III–VII progression in A minor (A1, F1, C2, G1) and their triads.
  const double roots[4] = {55.0, 43.65, 65.41, 49.0};
  for (int b = 0; p.silence_s + b * beat < total_s - 0.05; ++b) {
    const double t = p.silence_s + b * beat;
    track.beat_times.push_back(t);
    const int in_bar = b % 4;
    const double root = roots[(b / 4) % 4];
    if (in_bar % 2 == 0 || p.four_on_the_floor) add_kick(y, sample_rate, t, p.kick_gain);
    if (in_bar % 2 == 1) add_snare(y, sample_rate, t, p.snare_gain, rng);
    if (p.syncopated_kick && in_bar == 1) add_kick(y, sample_rate, t + beat / 2, 0.8 * p.kick_gain);
    for (int h = 0; h < p.hat_subdivision; ++h) {
      if (p.offbeat_hats && 2 * h != p.hat_subdivision) continue;
      add_noise_hit(y, sample_rate, t + h * beat / p.hat_subdivision,
                    p.hat_gain * (h == 0 ? 1.0 : 0.7), 0.015, true, rng);
    }
    if (p.bass_gain > 0) {
      add_note(y, sample_rate, t, beat / 2, root, p.bass_gain);
      add_note(y, sample_rate, t + beat / 2, beat / 2, root * (in_bar == 3 ? 1.5 : 2.0),
               0.7 * p.bass_gain);
    }
    if (p.chord_gain > 0 && in_bar == 0) {
      for (const double ratio : {4.0, 4.0 * 1.1892, 4.0 * 1.4983}) {  // root, minor third, fifth
        add_note(y, sample_rate, t, 4 * beat, root * ratio, p.chord_gain);
      }
    }
  }
  // Keep the peak below full scale.
  float peak = 0.0f;
  for (const float v : y) peak = std::max(peak, std::abs(v));
  if (peak > 0.95f) {
    for (float& v : y) v *= 0.95f / peak;
  }
  return track;
}

std::vector<float> tone(double hz, double duration_s, int sample_rate, double amplitude) {
  std::vector<float> y(static_cast<size_t>(duration_s * sample_rate));
  for (size_t i = 0; i < y.size(); ++i) {
    y[i] = static_cast<float>(amplitude *
                              std::sin(kTwoPi * hz * static_cast<double>(i) / sample_rate));
  }
  return y;
}

BeatScore score_beats(const std::vector<double>& estimated, const std::vector<double>& truth,
                      double tolerance_s) {
  BeatScore s;
  const auto nearest = [](const std::vector<double>& from, double t) {
    double best = 1e9;
    for (const double x : from) best = std::min(best, std::abs(x - t));
    return best;
  };
  int found = 0;
  double error = 0.0;
  for (const double t : truth) {
    const double d = nearest(estimated, t);
    if (d <= tolerance_s) {
      ++found;
      error += d;
    }
  }
  int spurious = 0;
  for (const double t : estimated) spurious += nearest(truth, t) > tolerance_s;
  s.found = truth.empty() ? 1.0 : static_cast<double>(found) / truth.size();
  s.spurious = estimated.empty() ? 0.0 : static_cast<double>(spurious) / estimated.size();
  s.mean_abs_error_s = found > 0 ? error / found : 0.0;
  return s;
}

}  // namespace dancerl::music::testing
