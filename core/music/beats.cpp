#include "core/music/beats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace dancerl::music {
namespace {

constexpr int kCombMultiples = 4;

// Adaptive threshold (Davies & Plumbley 2007): the envelope minus its moving mean over
// ±radius frames, half-wave rectified, so the autocorrelation sees peaks, not loudness.
std::vector<double> rectified_novelty(std::span<const float> envelope, int radius) {
  const int n = static_cast<int>(envelope.size());
  std::vector<double> prefix(static_cast<size_t>(n) + 1, 0.0);
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + envelope[i];
  std::vector<double> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - radius);
    const int hi = std::min(n - 1, i + radius);
    const double mean = (prefix[hi + 1] - prefix[lo]) / (hi - lo + 1);
    out[i] = std::max(0.0, envelope[i] - mean);
  }
  return out;
}

std::vector<double> gaussian_smooth(const std::vector<double>& x, double sigma) {
  const int n = static_cast<int>(x.size());
  const int half = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> out(x.size(), 0.0);
  for (int i = 0; i < n; ++i) {
    double sum = 0.0, weight = 0.0;
    for (int k = std::max(-half, -i); k <= half && i + k < n; ++k) {
      const double g = std::exp(-0.5 * k * k / (sigma * sigma));
      sum += g * x[i + k];
      weight += g;
    }
    out[i] = sum / weight;
  }
  return out;
}

// Unbiased autocorrelation r[L] = Σ_t x[t]·x[t+L] / (n − L), L = 0 .. max_lag.
std::vector<double> autocorrelation(const std::vector<double>& x, int max_lag) {
  const int n = static_cast<int>(x.size());
  std::vector<double> r(static_cast<size_t>(max_lag) + 1, 0.0);
  for (int lag = 0; lag <= max_lag && lag < n; ++lag) {
    double sum = 0.0;
    for (int t = 0; t + lag < n; ++t) sum += x[t] * x[t + lag];
    r[lag] = sum / (n - lag);
  }
  return r;
}

double interpolate(const std::vector<double>& r, double lag) {
  const int i = static_cast<int>(std::floor(lag));
  if (i < 0 || i + 1 >= static_cast<int>(r.size())) return 0.0;
  const double f = lag - i;
  return (1.0 - f) * r[i] + f * r[i + 1];
}

double log_prior(double bpm, const BeatTrackerConfig& c) {
  const double z = std::log2(bpm / c.prior_bpm) / c.prior_octaves;
  return -0.5 * z * z;
}

// Ellis (2007) eq. 3 by dynamic programming: C(t) = O(t) + max(0, max_d [C(t − d) −
// α·log(d/p)²]) over d in [p/2, 2p]; a chain may start anywhere (the 0 branch).
// Returns the beat frames along the best chain.
std::vector<int> dynamic_programming(const std::vector<double>& local, double period,
                                     double tightness) {
  const int n = static_cast<int>(local.size());
  const int d_min = std::max(1, static_cast<int>(std::lround(period / 2)));
  const int d_max = static_cast<int>(std::lround(2 * period));
  std::vector<double> penalty(static_cast<size_t>(d_max) + 1, 0.0);
  for (int d = d_min; d <= d_max; ++d) {
    const double x = std::log(d / period);
    penalty[d] = tightness * x * x;
  }
  std::vector<double> cumulative(static_cast<size_t>(n), 0.0);
  std::vector<int> backlink(static_cast<size_t>(n), -1);
  for (int t = 0; t < n; ++t) {
    double best = 0.0;
    int from = -1;
    for (int d = d_min; d <= d_max && t - d >= 0; ++d) {
      const double s = cumulative[t - d] - penalty[d];
      if (s > best) {
        best = s;
        from = t - d;
      }
    }
    cumulative[t] = local[t] + best;
    backlink[t] = from;
  }
  // The last beat: the best chain end within the final period. (librosa's rule, the last
  // local maximum of C above half their median, takes the last frame whenever C is still
  // rising there, and the chain then bends off the grid to reach it.)
  const int tail = std::max(1, static_cast<int>(std::lround(period)));
  int last = n - 1;
  for (int t = n - 1; t >= std::max(0, n - tail); --t) {
    if (cumulative[t] > cumulative[last]) last = t;
  }
  std::vector<int> beats;
  for (int t = last; t >= 0; t = backlink[t]) beats.push_back(t);
  std::reverse(beats.begin(), beats.end());
  return beats;
}

// Drops leading and trailing beats whose salience is below kTrimFraction of the median
// beat's: beats the chain carried into silence or steady noise before the music, or into
// the decay after its last hit. Salience = the largest local score within ±1 frame of the
// beat minus the median local score over the period around it, so hiss, which has
// strength but no peaks that stand out, counts as nothing. (librosa's __trim_beats
// compares a 5-beat smoothed strength with half its RMS; the smoothing lets the strong
// final hit lift an empty beat after it over the threshold, and a plain first beat after
// silence fall under it.)
constexpr double kTrimFraction = 0.25;
std::vector<int> trim_beats(const std::vector<double>& local, std::vector<int> beats,
                            double period) {
  const int n = static_cast<int>(beats.size());
  if (n == 0) return beats;
  const int frames = static_cast<int>(local.size());
  const int half = std::max(1, static_cast<int>(std::lround(period / 2)));
  std::vector<double> salience(static_cast<size_t>(n));
  std::vector<double> around;
  for (int i = 0; i < n; ++i) {
    const int b = beats[i];
    double peak = local[b];
    if (b > 0) peak = std::max(peak, local[b - 1]);
    if (b + 1 < frames) peak = std::max(peak, local[b + 1]);
    around.assign(local.begin() + std::max(0, b - half),
                  local.begin() + std::min(frames, b + half + 1));
    std::nth_element(around.begin(), around.begin() + around.size() / 2, around.end());
    salience[i] = peak - around[around.size() / 2];
  }
  std::vector<double> sorted = salience;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  const double threshold = kTrimFraction * sorted[n / 2];
  int first = 0, last = n - 1;
  while (first <= last && salience[first] < threshold) ++first;
  while (last >= first && salience[last] < threshold) --last;
  return std::vector<int>(beats.begin() + first, beats.begin() + last + 1);
}

// 60 / the slope of the least-squares line through (beat number, time). Beat numbers
// count the periods between consecutive beats, so one skipped beat does not halve the
// tempo. Falls back to the estimate with fewer than 2 beats.
double fitted_tempo(const std::vector<double>& times, double period_s) {
  if (times.size() < 2) return 60.0 / period_s;
  std::vector<double> number(times.size(), 0.0);
  for (size_t i = 1; i < times.size(); ++i) {
    number[i] = number[i - 1] + std::max(1.0, std::round((times[i] - times[i - 1]) / period_s));
  }
  const double k = static_cast<double>(times.size());
  const double mean_n = std::accumulate(number.begin(), number.end(), 0.0) / k;
  const double mean_t = std::accumulate(times.begin(), times.end(), 0.0) / k;
  double snn = 0.0, snt = 0.0;
  for (size_t i = 0; i < times.size(); ++i) {
    snn += (number[i] - mean_n) * (number[i] - mean_n);
    snt += (number[i] - mean_n) * (times[i] - mean_t);
  }
  return snt > 0.0 ? 60.0 * snn / snt : 60.0 / period_s;
}

}  // namespace

double estimate_tempo(std::span<const float> envelope, const BeatTrackerConfig& config) {
  const double lag_min = 60.0 * config.fps / config.max_bpm;  // frames per beat
  const double lag_max = 60.0 * config.fps / config.min_bpm;
  const int n = static_cast<int>(envelope.size());
  if (n < 2 * lag_max) return 0.0;
  // ±0.1 s for the moving mean: shorter than any beat period in range.
  const auto novelty = rectified_novelty(envelope, std::max(1, static_cast<int>(0.1 * config.fps)));
  const int max_lag = std::min(n - 1, static_cast<int>(std::ceil(kCombMultiples * lag_max)) + 1);
  // At 30 fps a beat period is rarely a whole number of frames (137 BPM: 13.14), so its
  // autocorrelation peak is split over two lags while a rival with an integer lag (90 BPM:
  // 20) stays sharp and wins. A Gaussian of σ = 1 frame widens every peak enough for the
  // interpolated comb to see the split ones whole (measured on 200 synthetic tracks: 36 →
  // 19 wrong tempi on the dB flux, 3 → 0 on a log(1 + 3000·P) flux).
  const auto smoothed = gaussian_smooth(novelty, 1.0);
  const auto r = autocorrelation(smoothed, max_lag);
  if (!(r[0] > 0.0)) return 0.0;
  // Comb over the multiples: a true beat period has peaks at every multiple, the half
  // period only at every other one, which weakens the "double tempo" error.
  double best_score = -std::numeric_limits<double>::infinity();
  double best_lag = 0.0;
  for (double lag = lag_min; lag <= lag_max; lag += 0.02) {
    double comb = 0.0;
    int used = 0;
    for (int p = 1; p <= kCombMultiples; ++p) {
      if (p * lag + 1 >= static_cast<double>(r.size())) break;
      comb += interpolate(r, p * lag);
      ++used;
    }
    if (used == 0 || comb <= 0.0) continue;
    const double score = std::log(comb / used / r[0]) + log_prior(60.0 * config.fps / lag, config);
    if (score > best_score) {
      best_score = score;
      best_lag = lag;
    }
  }
  return best_lag > 0.0 ? 60.0 * config.fps / best_lag : 0.0;
}

BeatTrack track_beats(std::span<const float> envelope, const BeatTrackerConfig& config) {
  BeatTrack out;
  const int n = static_cast<int>(envelope.size());
  out.estimated_bpm = estimate_tempo(envelope, config);
  if (out.estimated_bpm <= 0.0) return out;
  const double period = 60.0 * config.fps / out.estimated_bpm;

  // librosa: the envelope over its standard deviation, smoothed with a Gaussian of
  // σ = period/32 frames, is the local score O(t).
  const double mean = std::accumulate(envelope.begin(), envelope.end(), 0.0) / n;
  double var = 0.0;
  for (const float e : envelope) var += (e - mean) * (e - mean);
  const double sd = std::sqrt(var / std::max(1, n - 1));
  if (!(sd > 0.0)) return out;
  const int half = static_cast<int>(std::ceil(period));
  std::vector<double> kernel(static_cast<size_t>(2 * half + 1));
  for (int k = -half; k <= half; ++k)
    kernel[k + half] = std::exp(-0.5 * std::pow(k * 32.0 / period, 2));
  std::vector<double> local(static_cast<size_t>(n), 0.0);
  for (int t = 0; t < n; ++t) {
    for (int k = -half; k <= half; ++k) {
      if (t + k >= 0 && t + k < n) local[t] += kernel[k + half] * envelope[t + k] / sd;
    }
  }

  const auto frames =
      trim_beats(local, dynamic_programming(local, period, config.tightness), period);

  // Refine: the nearest local maximum of the envelope within ±radius frames (ties: the
  // stronger), ignoring ripples under kRefineFloor of the window's largest value; then the
  // vertex of the parabola through it and its neighbours (sub-frame position). The
  // strongest peak instead would jump to a loud off-beat hit (a swung pickup 3 frames
  // early on a corpus hip-hop track).
  constexpr float kRefineFloor = 0.3f;
  const int radius = config.refine_radius_frames;
  for (const int b : frames) {
    const int lo = std::max(0, b - radius), hi = std::min(n - 1, b + radius);
    const float window_max = *std::max_element(envelope.begin() + lo, envelope.begin() + hi + 1);
    int peak = b;
    int best_distance = radius + 1;
    for (int t = lo; t <= hi; ++t) {
      const bool is_max = (t == 0 || envelope[t] > envelope[t - 1]) &&
                          (t == n - 1 || envelope[t] >= envelope[t + 1]);
      if (!is_max || envelope[t] < kRefineFloor * window_max) continue;
      const int distance = std::abs(t - b);
      if (distance < best_distance || (distance == best_distance && envelope[t] > envelope[peak])) {
        peak = t;
        best_distance = distance;
      }
    }
    double offset = 0.0;
    if (peak > 0 && peak + 1 < n) {
      const double a = envelope[peak - 1], c = envelope[peak], d = envelope[peak + 1];
      const double curvature = a - 2 * c + d;
      if (curvature < 0.0) offset = std::clamp(0.5 * (a - d) / curvature, -0.5, 0.5);
    }
    const double frame = config.envelope_start_frame + peak + offset;
    const double time_s = std::max(0.0, frame / config.fps);
    if (!out.beat_times_s.empty() && time_s <= out.beat_times_s.back()) continue;
    out.beat_times_s.push_back(time_s);
    out.beat_frames.push_back(std::max(0, static_cast<int>(std::lround(frame))));
  }
  out.tempo_bpm = fitted_tempo(out.beat_times_s, period / config.fps);
  return out;
}

std::vector<double> beats_in_window(std::span<const double> beat_times_s, long start_frame,
                                    long frames, double fps) {
  std::vector<double> out;
  const double t0 = start_frame / fps, t1 = (start_frame + frames) / fps;
  for (const double b : beat_times_s)
    if (b >= t0 && b < t1) out.push_back(b - t0);
  return out;
}

}  // namespace dancerl::music
